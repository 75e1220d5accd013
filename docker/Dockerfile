# SkyArm container image: multi-stage, Debian bookworm, every package from apt.
#
#   docker build -f docker/Dockerfile --target runtime -t skyarm:latest .   # from the repository root
#   scripts/docker-demo.sh                                                 # the same, then the compose demo
#
# Stages, in file order:
#   runtime-base  bookworm-slim with only the shared libraries the executables link (Fast DDS 2.9
#                 and what it pulls in, spdlog, fmt, yaml-cpp, zstd), iproute2 (routes to the
#                 other compose network, `tc netem` in the override), the QoS profiles, configs,
#                 scenarios and the container scripts. No compiler, no Java, no Python: the logger
#                 runs with --no-plots in containers (plot on the host from the CSV or the MCAP).
#   build         the build dependencies of scripts/setup.sh (minus tests, plots, benchmarks) and a
#                 Release build of the component executables and the skyarm tool.
#   runtime       runtime-base plus the stripped executables of "build": the image compose runs.
# docker/Dockerfile.prebuilt puts executables built on the host on top of runtime-base instead
# of compiling them again (the docker e2e test does that to stay within the CI budget); the
# classic builder builds every stage before the target, so runtime-base comes first.
#
# The executables' built-in default paths point into the build tree; every compose command
# therefore passes --config, --profiles and --scenario explicitly.
ARG DEBIAN_IMAGE=debian:bookworm-slim

FROM ${DEBIAN_IMAGE} AS runtime-base
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libspdlog1.10 libfmt9 libyaml-cpp0.7 libzstd1 zlib1g iproute2 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /opt/skyarm --shell /usr/sbin/nologin skyarm \
 && mkdir -p /recordings && chown skyarm /recordings
COPY deploy/ /opt/skyarm/deploy/
COPY docker/entrypoint.sh docker/router.sh docker/make-profiles.sh docker/initial-peers.xml /opt/skyarm/docker/
RUN /opt/skyarm/docker/make-profiles.sh /opt/skyarm/deploy/qos/skyarm_profiles.xml \
      /opt/skyarm/docker/initial-peers.xml /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml
ENV PATH=/opt/skyarm/bin:$PATH \
    SKYARM_PROFILES=/opt/skyarm/deploy/qos/skyarm_profiles.docker.xml
WORKDIR /opt/skyarm
VOLUME ["/recordings"]
ENTRYPOINT ["/opt/skyarm/docker/entrypoint.sh"]
CMD ["plant", "--help"]

FROM ${DEBIAN_IMAGE} AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      cmake ninja-build g++ pkg-config python3 \
      libeigen3-dev libyaml-cpp-dev libspdlog-dev libcli11-dev nlohmann-json3-dev \
      libfastrtps-dev libfastcdr-dev fastddsgen openjdk-17-jre-headless \
      libzstd-dev zlib1g-dev libwebsocketpp-dev libasio-dev \
 && rm -rf /var/lib/apt/lists/*
# Only what the compile reads: editing deploy/ or docker/ does not start a rebuild.
WORKDIR /src
COPY CMakeLists.txt ./
COPY common/ common/
COPY idl/ idl/
COPY components/ components/
COPY tools/ tools/
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DSKYARM_BUILD_TESTS=OFF -DSKYARM_BUILD_BENCH=OFF \
 && targets="plant reference observer controller logger monitor bridge skyarm" \
 && ninja -C /build $targets \
 && mkdir -p /out/bin \
 && for t in $targets; do cp "/build/bin/$t" /out/bin/; done \
 && strip /out/bin/*

FROM runtime-base AS runtime
COPY --from=build /out/bin/ /opt/skyarm/bin/
RUN if ldd /opt/skyarm/bin/* | grep 'not found'; then echo "a shared library is missing" >&2; exit 1; fi
