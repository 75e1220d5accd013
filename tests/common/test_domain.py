"""tests/common/test_domain.h for Python tests: a DDS domain id no other live process holds.

acquire_test_domain() flocks /tmp/skyarm-test-domains/<id>.lock for the first free id in
[1, 232], from a pid-derived start, and keeps the lock (its open file) until the process exits;
the kernel drops it when the process dies, also on SIGKILL.
"""

import fcntl
import os

FIRST, LAST = 1, 232
_held = []


def acquire_test_domain():
    d = "/tmp/skyarm-test-domains"
    os.makedirs(d, exist_ok=True)
    try:
        os.chmod(d, 0o777)
    except OSError:
        pass
    span = LAST - FIRST + 1
    start = os.getpid() % span
    for i in range(span):
        dom = FIRST + (start + i) % span
        f = open(os.path.join(d, "%d.lock" % dom), "a+")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held.append(f)  # the open file holds the lock
        return dom
    raise RuntimeError("no free DDS test domain in [%d, %d]: too many tests running at once" % (FIRST, LAST))
