# SkyArm container image (issue 7): multi-stage, Debian bookworm, every package from apt.
#
#   docker build -f docker/Dockerfile -t skyarm:latest .        # from the repository root
#
# Stage "build": the build dependencies of scripts/setup.sh (minus tests, plots, benchmarks),
# a Release build of the component executables and the skyarm tool only (the monitor too when
# the tree has that target). Stage "runtime" (the default, small): bookworm-slim with only
# the shared libraries the executables link (ldd: Fast DDS 2.9 and what it pulls in, spdlog,
# fmt, yaml-cpp, zstd) plus iproute2 (routes to the other compose network, `tc netem` in the
# override), the binaries, the QoS profiles, configs and scenarios. No compiler, no Java, no
# Python: the logger runs with --no-plots in containers (plot on the host from the CSV).
#
# The binaries' built-in default paths point into /src (the build tree); every compose
# command therefore passes --config, --profiles and --scenario explicitly.
#
# NOT RUN on the development machine (no Docker engine there); linted statically by
# tests/integration/docker_config_test.py (every COPY source exists, every apt package exists
# in `apt-cache policy`). See docker/README.md.
ARG DEBIAN_IMAGE=debian:bookworm-slim

FROM ${DEBIAN_IMAGE} AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      cmake ninja-build g++ pkg-config \
      libeigen3-dev libyaml-cpp-dev libspdlog-dev libcli11-dev nlohmann-json3-dev \
      libfastrtps-dev libfastcdr-dev fastddsgen openjdk-17-jre-headless \
      libzstd-dev zlib1g-dev libwebsocketpp-dev libasio-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY common/ common/
COPY idl/ idl/
COPY components/ components/
COPY tools/ tools/
COPY deploy/ deploy/
COPY docker/ docker/
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DSKYARM_BUILD_TESTS=OFF -DSKYARM_BUILD_BENCH=OFF \
 && targets="plant reference observer controller logger bridge skyarm" \
 && if ninja -C /build -t targets all | grep -q '^monitor:'; then targets="$targets monitor"; fi \
 && ninja -C /build $targets \
 && mkdir -p /out/bin \
 && for t in $targets; do cp "/build/bin/$t" /out/bin/; done \
 && strip /out/bin/* \
 && docker/make-profiles.sh deploy/qos/skyarm_profiles.xml docker/initial-peers.xml \
      /out/skyarm_profiles.docker.xml

FROM ${DEBIAN_IMAGE} AS runtime
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libspdlog1.10 libfmt9 libyaml-cpp0.7 libzstd1 zlib1g iproute2 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /opt/skyarm --shell /usr/sbin/nologin skyarm \
 && mkdir -p /recordings && chown skyarm /recordings
COPY --from=build /out/bin/ /opt/skyarm/bin/
COPY --from=build /out/skyarm_profiles.docker.xml /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml
COPY deploy/qos/ /opt/skyarm/deploy/qos/
COPY deploy/config/ /opt/skyarm/deploy/config/
COPY deploy/scenarios/ /opt/skyarm/deploy/scenarios/
COPY deploy/verify/ /opt/skyarm/deploy/verify/
COPY docker/config/ /opt/skyarm/docker/config/
COPY docker/entrypoint.sh /opt/skyarm/docker/entrypoint.sh
ENV PATH=/opt/skyarm/bin:$PATH \
    SKYARM_PROFILES=/opt/skyarm/deploy/qos/skyarm_profiles.docker.xml
WORKDIR /opt/skyarm
VOLUME ["/recordings"]
ENTRYPOINT ["/opt/skyarm/docker/entrypoint.sh"]
CMD ["plant", "--help"]
