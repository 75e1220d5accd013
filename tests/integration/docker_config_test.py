#!/usr/bin/python3
"""Validation of docker/ without a Docker engine. CTest label integration. The real engine run
is tests/e2e/docker_demo_test.sh (label docker).

    docker_config_test.py --source <repo> --build <build dir>

What it checks (each failure names the file, service and rule; exit 1 on any failure):
  1. compose: `docker-compose -f docker/docker-compose.yml config` (Debian's docker-compose
     1.29) accepts the file alone and with docker/docker-compose.tc.yml, with and without
     SKYARM_NETEM set; the services are the expected ones; the ground components (every one
     but the observer) join the network and IPC namespaces of the service "ground" (the pod),
     which is on the ground network only, and the observer is on the flight network only with a
     private IPC namespace, so the observer and the controllers share no network; only the
     router joins both networks; every component pins its participant profile (the loop
     skyarm_participant_udp, the recorders skyarm_participant_recorder); every service has a
     health check; the logger mounts the recordings volume; the standby controller's strength
     is below the primary's.
  2. commands: every service's command from the `config` output, with the image paths mapped
     to this tree (/opt/skyarm/bin -> <build>/bin, /opt/skyarm/deploy -> <repo>/deploy,
     /opt/skyarm/docker -> <repo>/docker, the generated profiles file -> a temp copy made by
     docker/make-profiles.sh, /recordings -> a temp dir), runs through docker/entrypoint.sh with
     `--check` appended, inside a throw-away network namespace whose interfaces (veth pairs inside it) carry the
     service's compose addresses (a pod member: the pod's), so SKYARM_ROUTES really get added and SKYARM_NETEM is really
     composed and parsed. Expect exit 0 and "configuration OK". Without SKYARM_NETEM, the
     entrypoint must leave SKYARM_NETEM unset.
  3. health checks: every `skyarm topic echo` health check (the shipped file has none: each
     check would start a DDS participant), mapped the same way, run with no system up: it must get past option parsing and fail with "no writer ... discovered" (exit
     1), not with a usage error (exit 2).
  4. Dockerfile, statically: FROM is Debian bookworm; every COPY source (outside --from) exists
     in the build context (the repository root); every --from=build source is produced by the
     build stage's RUN; every apt package has an install candidate in `apt-cache policy`; the
     runtime stage's packages (with their dependencies) cover every shared library the built
     executables link (ldd + dpkg -S); the build stage's COPY set configures with CMake exactly
     as in the image (-DSKYARM_BUILD_TESTS=OFF -DSKYARM_BUILD_BENCH=OFF) and has the targets
     the build stage builds; the shell scripts parse (sh -n); make-profiles.sh puts the
     initial peers into skyarm_participant_udp and skyarm_participant_recorder only, 16
     participant ids per peer into every UDPv4 transport, and the result is well-formed XML.
Needs root for step 2 (network namespaces); without root step 2 runs the commands without a
namespace and without SKYARM_ROUTES, and says so.
"""

import argparse
import fnmatch
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import yaml

FAILURES = []
NOTES = []


sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "common"))
from test_domain import acquire_test_domain  # noqa: E402  (tests/common/test_domain.py)


def fail(msg):
    FAILURES.append(msg)
    print("FAIL: " + msg, flush=True)


def ok(msg):
    print("ok: " + msg, flush=True)


def run(cmd, env=None, cwd=None, timeout=60):
    return subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)


COMPONENTS = {"plant", "reference", "observer", "controller", "controller-standby", "logger", "monitor", "bridge"}
EXPECTED_SERVICES = COMPONENTS | {"router", "ground"}
POD = COMPONENTS - {"observer"}  # the ground station: in the namespaces of the service "ground"
IMAGE_PROFILES = "/opt/skyarm/deploy/qos/skyarm_profiles.docker.xml"


def compose_config(source, files, netem):
    env = dict(os.environ)
    env.pop("SKYARM_NETEM", None)
    if netem is not None:
        env["SKYARM_NETEM"] = netem
    cmd = ["docker-compose"]
    for f in files:
        cmd += ["-f", os.path.join(source, "docker", f)]
    cmd.append("config")
    r = run(cmd, env=env, cwd=source)
    label = " + ".join(files) + (" with SKYARM_NETEM=" + netem if netem else "")
    if r.returncode != 0:
        fail("docker-compose config rejects %s: %s" % (label, r.stderr.strip()))
        return None
    ok("docker-compose config accepts " + label)
    return yaml.safe_load(r.stdout)


def check_structure(cfg, tc):
    services = cfg.get("services", {})
    if set(services) != EXPECTED_SERVICES:
        fail("services are %s, expected %s" % (sorted(services), sorted(EXPECTED_SERVICES)))
    nets = {name: set((svc.get("networks") or {}).keys()) for name, svc in services.items()}
    for name in sorted(POD):
        for key in ("network_mode", "ipc"):
            if services[name].get(key) != "service:ground":
                fail("service %s: %s is %s, expected service:ground (the pod)" % (name, key, services[name].get(key)))
        if nets[name]:
            fail("service %s is in the pod and on networks %s too" % (name, sorted(nets[name])))
    if nets.get("ground") != {"ground"} or services.get("ground", {}).get("ipc") != "shareable":
        fail("the pod service 'ground' must be on the ground network only with a shareable IPC namespace")
    if nets.get("observer") != {"flight"} or services.get("observer", {}).get("ipc") != "private":
        fail("the observer must be on the flight network only with a private IPC namespace (the other host)")
    # Only the router joins both networks: a participant on two networks announces both
    # addresses and every writer sends it each sample twice.
    for name, n in nets.items():
        if name != "router" and len(n) > 1:
            fail("%s is on %s: only the router may join both networks" % (name, sorted(n)))
    if nets.get("router") != {"flight", "ground"}:
        fail("router must be on both networks, is on %s" % nets.get("router"))
    for name, svc in services.items():
        if "healthcheck" not in svc or not svc["healthcheck"].get("test"):
            fail("service %s has no health check" % name)
        if name in COMPONENTS:
            cmd = svc.get("command", [])
            # The recorders on the large-buffer profile, the loop on the plain UDPv4 one.
            want = "skyarm_participant_recorder" if name in ("logger", "monitor", "bridge") else "skyarm_participant_udp"
            if want not in cmd or cmd[cmd.index(want) - 1] != "--participant-profile":
                fail("service %s does not pin --participant-profile %s" % (name, want))
    logger_volumes = [str(v) for v in services.get("logger", {}).get("volumes", [])]
    if not any("/recordings" in v for v in logger_volumes):
        fail("logger does not mount the recordings volume: %s" % logger_volumes)

    def strength(svc):
        cmd = services[svc]["command"]
        return int(cmd[cmd.index("--strength") + 1])
    if strength("controller-standby") >= strength("controller"):
        fail("controller-standby strength %d is not below controller's %d"
             % (strength("controller-standby"), strength("controller")))
    if tc:
        router = services["router"]
        if "NET_ADMIN" not in router.get("cap_add", []) or not router["environment"].get("SKYARM_TC_NETEM"):
            fail("tc override: router lacks NET_ADMIN or SKYARM_TC_NETEM")
        for s in ("observer", "controller", "controller-standby"):
            if services[s]["environment"].get("SKYARM_LINK_NETEM"):
                fail("tc override: %s still injects latency in user space" % s)
    ok("compose structure (%s)" % ("with the tc override" if tc else "base file"))


class PathMap:
    def __init__(self, source, build, profiles, recordings):
        self.pairs = [
            (IMAGE_PROFILES, profiles),
            ("/opt/skyarm/bin/", os.path.join(build, "bin") + "/"),
            ("/opt/skyarm/deploy/", os.path.join(source, "deploy") + "/"),
            ("/opt/skyarm/docker/", os.path.join(source, "docker") + "/"),
            ("/recordings", recordings),
        ]

    def __call__(self, text):
        for image, local in self.pairs:
            text = text.replace(image, local)
        return text


def service_addresses(services, name):
    """The addresses of a service's network namespace: its own, or (network_mode service:X) X's."""
    svc = services[name]
    mode = svc.get("network_mode") or ""
    if mode.startswith("service:"):
        svc = services[mode[len("service:"):]]
    return [n.get("ipv4_address") for n in (svc.get("networks") or {}).values() if n and n.get("ipv4_address")]


def in_namespace(ns, addresses, cmd):
    """A command list that runs `cmd` inside a fresh namespace with `addresses` on veth ends."""
    setup = ["ip netns add %s" % ns, "ip -n %s link set lo up" % ns]
    for i, a in enumerate(addresses):
        setup += ["ip -n %s link add d%d type veth peer name p%d" % (ns, i, i),  # no dummy module here
                  "ip -n %s addr add %s/24 dev d%d" % (ns, a, i),
                  "ip -n %s link set p%d up" % (ns, i),
                  "ip -n %s link set d%d up" % (ns, i)]
    for c in setup:
        r = run(shlex.split(c))
        if r.returncode != 0:
            raise RuntimeError("%s: %s" % (c, r.stderr.strip()))
    return ["ip", "netns", "exec", ns] + cmd


def check_commands(cfg, source, build, paths, netem, use_netns):
    services = cfg["services"]
    entry = os.path.join(source, "docker", "entrypoint.sh")
    for name in sorted(COMPONENTS):
        svc = services[name]
        exe = paths(svc["command"][0])
        if not os.path.exists(exe):
            fail("%s: %s is not built" % (name, exe))
            continue
        cmd = [paths(a) for a in svc["command"]] + ["--check"]
        env = {"PATH": "/usr/sbin:/usr/bin:/sbin:/bin", "HOME": "/tmp"}
        for k, v in (svc.get("environment") or {}).items():
            env[k] = paths(str(v))
        env["SKYARM_RUN_AS_ROOT"] = "1"  # the build tree need not be readable by uid 10001
        if not use_netns:
            env.pop("SKYARM_ROUTES", None)
        ns = "skyarmdc%d%s" % (os.getpid(), re.sub(r"[^a-z]", "", name))[:30]
        try:
            full = [entry] + cmd
            if use_netns:
                full = in_namespace(ns, service_addresses(services, name), full)
            r = run(full, env=env, timeout=60)
        finally:
            if use_netns:
                run(["ip", "netns", "delete", ns])
        out = r.stdout + r.stderr
        label = "%s (%s)" % (name, "SKYARM_NETEM=" + netem if netem else "no netem")
        if r.returncode != 0 or "configuration OK" not in out:
            fail("%s: `%s` exited %d:\n%s" % (label, " ".join(cmd), r.returncode, out.strip()))
            continue
        link = bool(svc.get("environment", {}).get("SKYARM_LINK_NETEM"))
        if link and netem:
            want = "entrypoint: SKYARM_NETEM=" + netem
            for d in svc["environment"]["SKYARM_NETEM_DST"].split():
                want += ",dst=" + d
            if want not in out:
                fail("%s: the entrypoint did not compose '%s':\n%s" % (label, want, out))
        elif "SKYARM_NETEM=" in out:
            fail("%s: SKYARM_NETEM set without a link spec:\n%s" % (label, out))
        if use_netns and svc.get("environment", {}).get("SKYARM_ROUTES"):
            if "entrypoint: route " + svc["environment"]["SKYARM_ROUTES"] not in out:
                fail("%s: the route was not added:\n%s" % (label, out))
        ok("%s: --check accepts `%s`" % (label, " ".join(svc["command"])))


def check_healthchecks(cfg, paths):
    domain = str(acquire_test_domain())
    for name, svc in sorted(cfg["services"].items()):
        test = svc["healthcheck"]["test"]
        text = " ".join(test[1:]) if test[0] in ("CMD", "CMD-SHELL") else " ".join(test)
        if "skyarm topic echo" not in text:
            continue
        text = text.replace("$${SKYARM_DOMAIN}", domain).replace("${SKYARM_DOMAIN}", domain)
        text = re.sub(r"--domain \S+", "--domain " + domain, text)
        text = re.sub(r"--wait \S+", "--wait 1", text)
        if test[0] == "CMD":
            argv = [paths(a) for a in test[1:]]
            argv[argv.index("--wait") + 1] = "1"
            argv[argv.index("--domain") + 1] = domain
            r = run(argv, timeout=30)
        else:
            r = run(["/bin/sh", "-c", paths(text) + " || (echo no-match >&2; exit 1)"], timeout=30)
        out = r.stdout + r.stderr
        if r.returncode != 1 or "no writer of" not in out:
            fail("health check of %s: exit %d, expected 1 with 'no writer' (flags accepted):\n%s"
                 % (name, r.returncode, out.strip()))
        else:
            ok("health check of %s parses (no system up: %s)" % (name, out.strip().splitlines()[0]))


def dockerfile_stages(path):
    lines, cur = [], ""
    for raw in open(path):
        line = raw.rstrip("\n")
        if line.strip().startswith("#") and not cur:
            continue
        if line.endswith("\\"):
            cur += line[:-1] + " "
            continue
        cur += line
        if cur.strip():
            lines.append(cur.strip())
        cur = ""
    return lines


def dockerignore_patterns(source):
    """The context filter of the classic builder (<root>/.dockerignore): a pattern per line,
    '**/' for any depth. BuildKit reads docker/Dockerfile.dockerignore, which must be the same."""
    root_file = os.path.join(source, ".dockerignore")
    patterns = [l.strip() for l in open(root_file) if l.strip() and not l.startswith("#")]
    buildkit = os.path.join(source, "docker", "Dockerfile.dockerignore")
    if open(root_file).read() != open(buildkit).read():
        fail(".dockerignore and docker/Dockerfile.dockerignore differ")
    return patterns + [p[3:] for p in patterns if p.startswith("**/")] + \
        [os.path.join("*", p[3:]) for p in patterns if p.startswith("**/")]


def check_dockerfile(source, build):
    path = os.path.join(source, "docker", "Dockerfile")
    lines = dockerfile_stages(path)
    args = {}
    stage = None
    stages = {}
    for line in lines:
        word, _, rest = line.partition(" ")
        word = word.upper()
        if word == "ARG" and "=" in rest:
            k, v = rest.split("=", 1)
            args[k] = v
        elif word == "FROM":
            image, _, name = rest.partition(" AS ")
            image = re.sub(r"\$\{(\w+)\}", lambda m: args.get(m.group(1), ""), image.strip())
            if image not in stages and not image.startswith("debian:bookworm"):
                fail("Dockerfile: FROM %s is not Debian bookworm" % image)
            stage = name.strip()
            stages[stage] = {"run": [], "copy": []}
        elif word == "RUN":
            stages[stage]["run"].append(rest)
        elif word == "COPY":
            stages[stage]["copy"].append(rest)
    if set(stages) != {"runtime-base", "build", "runtime"}:
        fail("Dockerfile stages are %s, expected runtime-base, build and runtime" % sorted(stages))
        return
    # COPY sources.
    for name, st in stages.items():
        for rest in st["copy"]:
            parts = shlex.split(rest)
            src_from = None
            if parts[0].startswith("--from="):
                src_from = parts[0].split("=", 1)[1]
                parts = parts[1:]
            for src in parts[:-1]:
                if src_from:
                    produced = any(src.rstrip("/") in r for r in stages[src_from]["run"])
                    if not produced:
                        fail("Dockerfile: COPY --from=%s %s: no RUN of stage %s produces it" % (src_from, src, src_from))
                elif not os.path.exists(os.path.join(source, src)):
                    fail("Dockerfile (stage %s): COPY source %s does not exist in the context %s" % (name, src, source))
                elif os.path.isfile(os.path.join(source, src)) and src.endswith(".sh") and \
                        not os.access(os.path.join(source, src), os.X_OK):
                    fail("Dockerfile: %s is not executable (COPY keeps the mode)" % src)
    ok("Dockerfile COPY sources exist")
    # apt packages.
    pkgs = {}
    for name, st in stages.items():
        pkgs[name] = []
        for rest in st["run"]:
            m = re.search(r"apt-get install (.*?)(&&|$)", rest)
            if m:
                pkgs[name] += [w for w in m.group(1).split() if not w.startswith("-")]
    for name, plist in pkgs.items():
        r = run(["apt-cache", "policy"] + plist)
        found = dict(re.findall(r"^(\S+):\n\s+Installed: .*\n\s+Candidate: (.*)$", r.stdout, re.M))
        for p in plist:
            if p not in found or found[p].strip() == "(none)":
                fail("Dockerfile (stage %s): apt package %s has no candidate in apt-cache policy" % (name, p))
    ok("Dockerfile apt packages exist: build %d, runtime %d" % (len(pkgs["build"]), len(pkgs["runtime-base"])))
    # Runtime libraries cover what the executables link.
    r = run(["apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests", "--no-conflicts",
             "--no-breaks", "--no-replaces", "--no-enhances", "--no-pre-depends"] + pkgs["runtime-base"])
    closure = set(pkgs["runtime-base"]) | {"libc6", "libgcc-s1", "libstdc++6"}  # in bookworm-slim
    closure |= {l.strip().split(":")[0] for l in r.stdout.splitlines() if l and not l.startswith(" ")}
    closure |= {l.split("Depends:")[1].strip().strip("<>").split(":")[0]
                for l in r.stdout.splitlines() if "Depends:" in l}
    needed = set()
    for exe in ("plant", "reference", "observer", "controller", "logger", "skyarm", "monitor"):
        f = os.path.join(build, "bin", exe)
        if not os.path.exists(f):
            continue
        for lib in re.findall(r"=> (/\S+)", run(["ldd", f]).stdout):
            d = run(["dpkg", "-S", os.path.realpath(lib)])
            if d.returncode != 0:
                d = run(["dpkg", "-S", lib])
            if d.returncode == 0:
                needed.add(d.stdout.split(":")[0])
    missing = sorted(needed - closure)
    if missing:
        fail("Dockerfile runtime stage lacks packages the executables link: %s" % missing)
    ok("runtime packages cover the linked libraries (%s)" % ", ".join(sorted(needed)))
    # The build stage's COPY set configures as in the image.
    ignored = dockerignore_patterns(source)

    def ignore(directory, names):
        rel = os.path.relpath(directory, source)
        return [n for n in names
                if any(fnmatch.fnmatch(os.path.normpath(os.path.join(rel, n)), p) for p in ignored)]
    with tempfile.TemporaryDirectory(prefix="skyarm-docker-ctx-") as tmp:
        ctx = os.path.join(tmp, "src")
        os.makedirs(ctx)
        for rest in stages["build"]["copy"]:
            parts = shlex.split(rest)
            for src in parts[:-1]:
                s = os.path.join(source, src)
                d = os.path.normpath(os.path.join(ctx, src.rstrip("/")))
                if os.path.isdir(s):
                    shutil.copytree(s, d, ignore=ignore, dirs_exist_ok=True)
                else:
                    shutil.copy2(s, d)
        b = os.path.join(ctx, "_build")
        r = run(["cmake", "-S", ctx, "-B", b, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                 "-DSKYARM_BUILD_TESTS=OFF", "-DSKYARM_BUILD_BENCH=OFF"], timeout=300)
        if r.returncode != 0:
            fail("the build stage's COPY set does not configure:\n%s" % (r.stdout[-2000:] + r.stderr[-3000:]))
        else:
            targets = run(["ninja", "-C", b, "-t", "targets", "all"]).stdout
            for t in ("plant", "reference", "observer", "controller", "logger", "skyarm"):
                if not re.search(r"^%s:" % t, targets, re.M):
                    fail("the build stage's tree has no target %s" % t)
            ok("the build stage's COPY set configures (cmake) and has every target")


def check_scripts_and_profiles(source, out_profiles):
    for s in ("entrypoint.sh", "router.sh", "make-profiles.sh"):
        r = run(["sh", "-n", os.path.join(source, "docker", s)])
        if r.returncode != 0:
            fail("docker/%s does not parse: %s" % (s, r.stderr))
    r = run([os.path.join(source, "docker", "make-profiles.sh"),
             os.path.join(source, "deploy", "qos", "skyarm_profiles.xml"),
             os.path.join(source, "docker", "initial-peers.xml"), out_profiles])
    if r.returncode != 0:
        fail("make-profiles.sh: %s" % r.stderr)
        return False
    ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    try:
        root = ET.parse(out_profiles).getroot()
    except ET.ParseError as e:
        fail("the generated profiles file is not well-formed XML: %s" % e)
        return False
    for p in root.iter("{%s}participant" % ns["d"]):
        peers = p.findall("d:rtps/d:builtin/d:initialPeersList/d:locator/d:udpv4/d:address", ns)
        addrs = [a.text for a in peers]
        if p.get("profile_name") in ("skyarm_participant_udp", "skyarm_participant_recorder"):
            if "239.255.0.1" not in addrs or "172.28.1.20" not in addrs or "172.28.2.10" not in addrs:
                fail("generated profiles: %s initial peers are %s" % (p.get("profile_name"), addrs))
        elif addrs:
            fail("generated profiles: %s got initial peers too" % p.get("profile_name"))
    for t in root.iter("{%s}transport_descriptor" % ns["d"]):
        if t.findtext("d:type", namespaces=ns) == "UDPv4" and t.findtext("d:maxInitialPeersRange", namespaces=ns) != "16":
            fail("generated profiles: transport %s does not reach 16 participant ids per initial peer (the pod has "
                 "up to eight participants on one address)" % t.findtext("d:transport_id", namespaces=ns))
    ok("make-profiles.sh: initial peers in skyarm_participant_udp and skyarm_participant_recorder only, "
       "16 participant ids per peer, well-formed XML")
    return True


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", required=True)
    ap.add_argument("--build", required=True)
    a = ap.parse_args()
    source, build = os.path.abspath(a.source), os.path.abspath(a.build)
    if shutil.which("docker-compose") is None:
        print("FAIL: docker-compose is not installed (scripts/setup.sh installs Debian's docker-compose)")
        return 1
    use_netns = os.geteuid() == 0 and run(["ip", "netns", "list"]).returncode == 0
    if not use_netns:
        NOTES.append("not root or no `ip netns`: commands checked without namespaces, SKYARM_ROUTES not applied")
        print("NOTE: " + NOTES[-1])
    with tempfile.TemporaryDirectory(prefix="skyarm-docker-test-") as tmp:
        profiles = os.path.join(tmp, "skyarm_profiles.docker.xml")
        recordings = os.path.join(tmp, "recordings")
        os.makedirs(recordings)
        check_scripts_and_profiles(source, profiles)
        paths = PathMap(source, build, profiles, recordings)
        base = compose_config(source, ["docker-compose.yml"], None)
        shaped = compose_config(source, ["docker-compose.yml"], "delay=10ms,jitter=1ms")
        tc = compose_config(source, ["docker-compose.yml", "docker-compose.tc.yml"], "delay=10ms")
        if base:
            check_structure(base, tc=False)
            check_commands(base, source, build, paths, None, use_netns)
            check_healthchecks(base, paths)
        if shaped:
            check_commands(shaped, source, build, paths, "delay=10ms,jitter=1ms", use_netns)
        if tc:
            check_structure(tc, tc=True)
        rt = compose_config(source, ["docker-compose.yml", "docker-compose.rt.yml"], None)
        if rt:
            check_structure(rt, tc=False)
            budget = sum(int(svc.get("cpu_rt_runtime", 0)) for svc in rt["services"].values())
            if budget > 950000:
                fail("docker-compose.rt.yml: the realtime shares sum to %d us, over the engine's 950000" % budget)
            for name, svc in rt["services"].items():
                if svc.get("cpu_rt_runtime") and "SYS_NICE" not in svc.get("cap_add", []):
                    fail("%s has a realtime share but no CAP_SYS_NICE" % name)
            ok("realtime override: shares sum to %d us of 950000" % budget)
        check_dockerfile(source, build)
    for n in NOTES:
        print("NOTE: " + n)
    if FAILURES:
        print("%d failure(s)" % len(FAILURES))
        return 1
    print("all docker/ checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
