# SkyArm as containers: one service per process, the paper scenario in realtime.
#
#   scripts/docker-demo.sh                       # engine, base image, image, the run, the outputs
#   docker build -f docker/Dockerfile --target runtime -t skyarm:latest .          # or by hand
#   docker-compose -f docker/docker-compose.yml --profile monitor up                # from the repo root
#   SKYARM_NETEM=delay=10ms docker-compose -f docker/docker-compose.yml up          # latency on the link
#   docker-compose -f docker/docker-compose.yml --profile bridge up                 # with the Foxglove bridge
#   docker-compose -f docker/docker-compose.yml -f docker/docker-compose.tc.yml up  # kernel tc netem
#
# Networks (fixed addresses, so the unicast discovery peers in docker/initial-peers.xml hold):
#   flight 172.28.1.0/24: the observer (.20), the router (.2)
#   ground 172.28.2.0/24: the ground station (.10), the router (.2)
# The ground station is a pod: the service "ground" holds one network namespace and one IPC
# namespace, and plant, reference, logger, monitor, bridge and both controllers join them
# (network_mode and ipc "service:ground"), so their samples to each other go over loopback and
# Fast DDS's data-sharing, as on one host. The observer is the "other host": its traffic to and
# from the ground crosses the router container (IP forwarding on), which is where the tc variant
# slows it. With one container per address, every sample crossed a veth and the bridge as a
# datagram to each reader, and the services used twice the CPU (docker/README.md, "What was
# run"). No service is on both networks but the router: a participant on two networks
# announces both addresses, and every writer then sends each sample to it twice.
# DDS discovery across the two networks: SPDP multicast stays inside one Docker bridge network,
# so the participants also announce themselves by unicast to the observer and the ground
# station (docker/make-profiles.sh puts docker/initial-peers.xml into the participant profiles
# of the image's profiles file, with 16 participant ids per peer address). Each side routes the
# other subnet via the router (SKYARM_ROUTES, added by docker/entrypoint.sh as root in the
# observer and in "ground", hence NET_ADMIN there; the processes run unprivileged). Transport:
# UDPv4 only (the shared-memory transport across containers discovers peers and then moves no
# data); inside the pod data-sharing carries the loop's samples.
#
# Latency injection on the observer-controller link: the host's SKYARM_NETEM (e.g.
# delay=10ms,jitter=1ms) reaches the observer and the controllers as SKYARM_LINK_NETEM; the
# entrypoint appends dst= filters for the other side's addresses, so only the link between the
# observer and the ground station is slowed, both ways (user-space, common/netem; the ground's
# other readers of the estimate, the logger and the monitor, see its delay too). Or
# docker-compose.tc.yml: kernel netem on the router.
#
# The run: the plant steps SKYARM_DURATION s (default: the scenario's 20 s), then publishes
# SIM_SHUTDOWN; every component exits 0; the logger writes its CSV, summary.json and the MCAP
# recording of every topic into the volume "recordings" (/recordings/run), the monitor its
# report. Hot swap: controller-standby runs the same law at a lower OWNERSHIP_STRENGTH (5 < 10)
# in shadow; `docker-compose stop controller` hands it the command stream.
version: "3.9"

x-skyarm: &skyarm
  image: ${SKYARM_IMAGE:-skyarm:latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
    target: runtime
  init: false
  restart: "no"
  stop_grace_period: 5s
  ipc: private

# Realtime execution (docs/realtime.md) in a container: the loop's services (plant, reference,
# observer, both controllers) request SCHED_FIFO at the priorities of deploy/launch/demo.yaml
# and locked memory. They get CAP_SYS_NICE and CAP_IPC_LOCK, which the entrypoint keeps (and
# nothing else) when it drops root. On a cgroup v1 host with realtime group scheduling, a
# container also needs a share of the engine's realtime budget: docker-compose.rt.yml gives
# them (scripts/docker-demo.sh adds it there). Where a process cannot get SCHED_FIFO it says so
# in one warning and runs SCHED_OTHER. The logger and the monitor run SCHED_OTHER.
# SKYARM_SCHED_POLICY=other SKYARM_LOCK_MEMORY=false turns realtime execution off;
# SKYARM_DDS_PRIORITY (default 0: the service's own) is the priority of Fast DDS's own threads
# in the loop's services (docs/realtime.md).

x-env: &env
  SKYARM_DOMAIN: ${SKYARM_DOMAIN:-0}

services:
  router:
    <<: *skyarm
    entrypoint: ["/bin/sh", "/opt/skyarm/docker/router.sh"]
    command: []
    environment:
      SKYARM_RUN_AS_ROOT: "1"
      SKYARM_ROUTER_SUBNETS: "172.28.1.0/24 172.28.2.0/24"
    sysctls:
      net.ipv4.ip_forward: "1"
    networks:
      flight: {ipv4_address: 172.28.1.2}
      ground: {ipv4_address: 172.28.2.2}
    healthcheck:
      test: ["CMD-SHELL", "test \"$$(cat /proc/sys/net/ipv4/ip_forward)\" = 1"]
      interval: 5s
      timeout: 3s
      retries: 3

  # The ground station's network namespace (a pod): every ground service joins it
  # (network_mode: service:ground), so their samples to each other go over loopback and only
  # the observer's cross the bridge networks and the router.
  ground:
    <<: *skyarm
    cap_add: [NET_ADMIN]
    environment:
      <<: *env
      SKYARM_ROUTES: "172.28.1.0/24 via 172.28.2.2"
    command: ["/bin/sh", "-c", "trap 'exit 0' TERM INT; sleep infinity & wait"]
    ipc: shareable
    # The bridge's port (--profile bridge) is published here: the pod's network namespace is this
    # service's.
    ports:
      - "127.0.0.1:8765:8765"
    depends_on: [router]
    networks:
      ground: {ipv4_address: 172.28.2.10}
    healthcheck:
      test: ["CMD-SHELL", "ip route | grep -q '^172.28.1.0/24 via 172.28.2.2'"]
      interval: 5s
      timeout: 3s
      retries: 3

  logger:
    <<: *skyarm
    environment: *env
    command: [/opt/skyarm/bin/logger, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_recorder,
              --config, /opt/skyarm/deploy/config/logger.yaml, --startup-timeout, "60",
              --out, /recordings/run, --mcap, /recordings/run/run.mcap, --no-plots]
    volumes:
      - recordings:/recordings
    depends_on: [ground]
    network_mode: "service:ground"
    ipc: "service:ground"
    healthcheck:
      test: ["CMD-SHELL", "grep -qa logger /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  reference:
    <<: *skyarm
    cap_add: [SYS_NICE, IPC_LOCK]
    environment: *env
    command: [/opt/skyarm/bin/reference, --sched-policy, "${SKYARM_SCHED_POLICY:-fifo}", --sched-priority, "46", --sched-dds-priority, "${SKYARM_DDS_PRIORITY:-0}",
              "--lock-memory=${SKYARM_LOCK_MEMORY:-true}", --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/reference.yaml, --startup-timeout, "60"]
    depends_on: [ground]
    network_mode: "service:ground"
    ipc: "service:ground"
    healthcheck:
      test: ["CMD-SHELL", "grep -qa reference /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  observer:
    <<: *skyarm
    cap_add: [NET_ADMIN, SYS_NICE, IPC_LOCK]
    environment:
      <<: *env
      SKYARM_ROUTES: "172.28.2.0/24 via 172.28.1.2"
      SKYARM_LINK_NETEM: ${SKYARM_NETEM:-}
      SKYARM_NETEM_DST: "172.28.2.10"
    command: [/opt/skyarm/bin/observer, --sched-policy, "${SKYARM_SCHED_POLICY:-fifo}", --sched-priority, "48", --sched-dds-priority, "${SKYARM_DDS_PRIORITY:-0}",
              "--lock-memory=${SKYARM_LOCK_MEMORY:-true}", --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/observer.yaml, --startup-timeout, "60"]
    depends_on: [router]
    networks:
      flight: {ipv4_address: 172.28.1.20}
    healthcheck:
      test: ["CMD-SHELL", "grep -qa observer /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  controller:
    <<: *skyarm
    cap_add: [SYS_NICE, IPC_LOCK]
    environment:
      <<: *env
      SKYARM_LINK_NETEM: ${SKYARM_NETEM:-}
      SKYARM_NETEM_DST: "172.28.1.20"
    command: [/opt/skyarm/bin/controller, --sched-policy, "${SKYARM_SCHED_POLICY:-fifo}", --sched-priority, "48", --sched-dds-priority, "${SKYARM_DDS_PRIORITY:-0}",
              "--lock-memory=${SKYARM_LOCK_MEMORY:-true}", --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/controller.yaml, --startup-timeout, "60",
              --law, pt-aftsmc, --id, controller/primary, --strength, "10"]
    depends_on: [ground]
    network_mode: "service:ground"
    ipc: "service:ground"
    healthcheck:
      test: ["CMD-SHELL", "grep -qa controller /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  controller-standby:
    <<: *skyarm
    cap_add: [SYS_NICE, IPC_LOCK]
    environment:
      <<: *env
      SKYARM_LINK_NETEM: ${SKYARM_NETEM:-}
      SKYARM_NETEM_DST: "172.28.1.20"
    command: [/opt/skyarm/bin/controller, --sched-policy, "${SKYARM_SCHED_POLICY:-fifo}", --sched-priority, "48", --sched-dds-priority, "${SKYARM_DDS_PRIORITY:-0}",
              "--lock-memory=${SKYARM_LOCK_MEMORY:-true}", --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/controller.yaml, --startup-timeout, "60",
              --law, pt-aftsmc, --id, controller/standby, --strength, "5"]
    depends_on: [ground]
    network_mode: "service:ground"
    ipc: "service:ground"
    healthcheck:
      test: ["CMD-SHELL", "grep -qa controller /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  monitor:
    <<: *skyarm
    profiles: [monitor]
    environment: *env
    command: [/opt/skyarm/bin/monitor, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_recorder,
              --config, /opt/skyarm/deploy/config/monitor.yaml, --startup-timeout, "60",
              --report, /recordings/monitor_report.json]
    volumes:
      - recordings:/recordings
    depends_on: [ground]
    network_mode: "service:ground"
    ipc: "service:ground"
    healthcheck:
      test: ["CMD-SHELL", "grep -qa monitor /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  # The live Foxglove view (docs/bridge.md), with --profile bridge: ws://127.0.0.1:8765 on the
  # host. It listens on every interface inside the container; the host publishes the port on
  # loopback only (the protocol has no authentication).
  bridge:
    <<: *skyarm
    profiles: [bridge]
    environment: *env
    command: [/opt/skyarm/bin/bridge, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_recorder,
              --config, /opt/skyarm/deploy/config/bridge.yaml,
              --address, 0.0.0.0, --port, "8765"]
    depends_on: [ground]
    network_mode: "service:ground"
    ipc: "service:ground"
    healthcheck:
      test: ["CMD-SHELL", "grep -qa bridge /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  plant:
    <<: *skyarm
    cap_add: [SYS_NICE, IPC_LOCK]
    environment: *env
    command: [/opt/skyarm/bin/plant, --sched-policy, "${SKYARM_SCHED_POLICY:-fifo}", --sched-priority, "50", --sched-dds-priority, "${SKYARM_DDS_PRIORITY:-0}",
              "--lock-memory=${SKYARM_LOCK_MEMORY:-true}", --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/plant.yaml, --startup-timeout, "60",
              --duration, "${SKYARM_DURATION:-20}",
              --min-state-readers, "${SKYARM_MIN_STATE_READERS:-4}",
              --min-truth-readers, "${SKYARM_MIN_TRUTH_READERS:-1}"]
    depends_on: [ground, logger, reference, observer, controller, controller-standby]
    network_mode: "service:ground"
    ipc: "service:ground"
    healthcheck:
      test: ["CMD-SHELL", "grep -qa plant /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

networks:
  flight:
    driver: bridge
    ipam:
      config: [{subnet: 172.28.1.0/24}]
  ground:
    driver: bridge
    ipam:
      config: [{subnet: 172.28.2.0/24}]

volumes:
  recordings: {}
