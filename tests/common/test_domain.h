#pragma once
/// @file
/// DDS domain ids for tests, exclusive across every process on this machine.
///
/// A test process that needs a domain takes an advisory lock (flock) on
/// `/tmp/skyarm-test-domains/<id>.lock` for the first free id, from a pid-derived start, in [kFirstTestDomain,
/// kLastTestDomain] and keeps it until the process exits; the kernel drops the lock when the
/// process dies, also on a crash or SIGKILL. So two tests running in parallel (ctest -j, or two
/// test runs at once) never share a domain, and no test ever sees another's traffic. Domain 0
/// stays free for demos. 232 is the largest id whose RTPS ports fit in 16 bits.

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace skyarm::testing {

inline constexpr int kFirstTestDomain = 1;
inline constexpr int kLastTestDomain = 232;

/// Locks and returns a domain id no other live process holds. Each call returns a new id;
/// throws std::runtime_error if all are taken.
inline int acquire_test_domain() {
  const std::string dir = "/tmp/skyarm-test-domains";
  if (::mkdir(dir.c_str(), 0777) != 0 && errno != EEXIST) {
    throw std::runtime_error("cannot create " + dir + ": " + std::strerror(errno));
  }
  ::chmod(dir.c_str(), 0777);
  // Start at an id derived from the process id, not at the lowest, so that a test does not
  // reuse at once the domain a test just left (whose processes may have been SIGKILLed).
  // (mcap_interop_recorded_run's missing samples, first blamed on that, were data-sharing in
  // lockstep: docs/decisions.md.) tests/common/test_domain.py does the same for Python tests.
  const int span = kLastTestDomain - kFirstTestDomain + 1;
  const int start = static_cast<int>(::getpid() % span);
  for (int i = 0; i < span; ++i) {
    const int id = kFirstTestDomain + (start + i) % span;
    const std::string path = dir + "/" + std::to_string(id) + ".lock";
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return id;  // fd stays open: held until exit
    ::close(fd);
  }
  throw std::runtime_error("no free DDS test domain in [1, 232]: too many tests running at once");
}

}  // namespace skyarm::testing
