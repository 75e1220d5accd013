# SkyArm as containers (issue 7): one service per process, the paper scenario in realtime.
#
#   docker build -f docker/Dockerfile -t skyarm:latest .
#   SKYARM_NETEM=delay=10ms docker-compose -f docker/docker-compose.yml up    # from the repo root
#   docker-compose -f docker/docker-compose.yml --profile monitor up          # with the monitor
#   docker-compose -f docker/docker-compose.yml --profile bridge up           # with the Foxglove bridge
#   docker-compose -f docker/docker-compose.yml -f docker/docker-compose.tc.yml up   # tc netem
#
# Networks (fixed addresses, so the unicast discovery peers in docker/initial-peers.xml hold):
#   flight 172.28.1.0/24: observer (.20) only there; plant .10, reference .11, logger .12,
#                         monitor .13, bridge .14, router .2
#   ground 172.28.2.0/24: controller (.30) and controller-standby (.31) only there; plant .10,
#                         reference .11, logger .12, monitor .13, bridge .14, router .2
# DDS discovery across compose networks: SPDP is multicast, and multicast stays inside one
# Docker bridge network; Docker also isolates bridge networks from each other, and DDS does not
# relay samples for others. So a container on both networks (plant, reference, logger,
# monitor) reaches both sides itself, but the estimate (observer -> controller) needs an IP
# path: the "router" container (on both, IP forwarding on), routes via it in the observer and
# the controllers (SKYARM_ROUTES, applied by docker/entrypoint.sh, hence their NET_ADMIN), and
# unicast initial peers so those two sides discover each other (docker/make-profiles.sh puts
# docker/initial-peers.xml into the participant profile skyarm_participant_udp of the image's
# profiles file). Transport: skyarm_participant_udp, UDPv4 only (shared memory across
# containers discovers peers and then moves no data).
#
# Latency injection on the observer-controller link: the host's SKYARM_NETEM (e.g.
# delay=10ms,jitter=1ms) reaches the observer and the controllers as SKYARM_LINK_NETEM;
# the entrypoint appends dst= filters for the other side's addresses, so only that link is
# slowed (user-space, common/netem). Or use docker-compose.tc.yml (kernel netem on the router).
#
# The run: the plant steps SKYARM_DURATION s (default: the scenario's 20 s), then publishes
# SIM_SHUTDOWN; every component exits 0 and the logger writes its CSV and summary.json into the
# volume "recordings" (/recordings). Hot swap: controller-standby runs the same law at a lower
# OWNERSHIP_STRENGTH (5 < 10) in shadow; stop "controller" and the plant takes the standby's
# commands. NOT RUN here (no Docker engine); validated by tests/integration/docker_config_test.py.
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

  logger:
    <<: *skyarm
    environment: *env
    command: [/opt/skyarm/bin/logger, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/logger.yaml, --startup-timeout, "60",
              --out, /recordings/run, --no-plots]
    volumes:
      - recordings:/recordings
    networks:
      flight: {ipv4_address: 172.28.1.12}
      ground: {ipv4_address: 172.28.2.12}
    healthcheck:
      test: ["CMD-SHELL", "grep -qa logger /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  reference:
    <<: *skyarm
    environment: *env
    command: [/opt/skyarm/bin/reference, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/reference.yaml, --startup-timeout, "60"]
    networks:
      flight: {ipv4_address: 172.28.1.11}
      ground: {ipv4_address: 172.28.2.11}
    healthcheck:
      test: [CMD, /opt/skyarm/bin/skyarm, topic, echo, skyarm/reference/trajectory, --count, "1",
             --wait, "5", --domain, "${SKYARM_DOMAIN:-0}",
             --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
             --participant-profile, skyarm_participant_udp]
      interval: 10s
      timeout: 8s
      retries: 3
      start_period: 30s

  observer:
    <<: *skyarm
    cap_add: [NET_ADMIN]
    environment:
      <<: *env
      SKYARM_ROUTES: "172.28.2.0/24 via 172.28.1.2"
      SKYARM_LINK_NETEM: ${SKYARM_NETEM:-}
      SKYARM_NETEM_DST: "172.28.2.30 172.28.2.31"
    command: [/opt/skyarm/bin/observer, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/observer.yaml, --startup-timeout, "60"]
    depends_on: [router]
    networks:
      flight: {ipv4_address: 172.28.1.20}
    healthcheck:
      test: [CMD, /opt/skyarm/bin/skyarm, topic, echo, skyarm/observer/status, --count, "1",
             --wait, "5", --domain, "${SKYARM_DOMAIN:-0}",
             --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
             --participant-profile, skyarm_participant_udp]
      interval: 10s
      timeout: 8s
      retries: 3
      start_period: 30s

  controller:
    <<: *skyarm
    cap_add: [NET_ADMIN]
    environment:
      <<: *env
      SKYARM_ROUTES: "172.28.1.0/24 via 172.28.2.2"
      SKYARM_LINK_NETEM: ${SKYARM_NETEM:-}
      SKYARM_NETEM_DST: "172.28.1.20"
    command: [/opt/skyarm/bin/controller, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/controller.yaml, --startup-timeout, "60",
              --law, pt-aftsmc, --id, controller/primary, --strength, "10"]
    depends_on: [router]
    networks:
      ground: {ipv4_address: 172.28.2.30}
    healthcheck:
      test: ["CMD-SHELL", "/opt/skyarm/bin/skyarm topic echo skyarm/controller/status --count 20 --wait 5 --domain $${SKYARM_DOMAIN} --profiles /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml --participant-profile skyarm_participant_udp | grep -q controller/primary"]
      interval: 10s
      timeout: 8s
      retries: 3
      start_period: 30s

  controller-standby:
    <<: *skyarm
    cap_add: [NET_ADMIN]
    environment:
      <<: *env
      SKYARM_ROUTES: "172.28.1.0/24 via 172.28.2.2"
      SKYARM_LINK_NETEM: ${SKYARM_NETEM:-}
      SKYARM_NETEM_DST: "172.28.1.20"
    command: [/opt/skyarm/bin/controller, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/controller.yaml, --startup-timeout, "60",
              --law, pt-aftsmc, --id, controller/standby, --strength, "5"]
    depends_on: [router]
    networks:
      ground: {ipv4_address: 172.28.2.31}
    healthcheck:
      test: ["CMD-SHELL", "/opt/skyarm/bin/skyarm topic echo skyarm/controller/status --count 20 --wait 5 --domain $${SKYARM_DOMAIN} --profiles /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml --participant-profile skyarm_participant_udp | grep -q controller/standby"]
      interval: 10s
      timeout: 8s
      retries: 3
      start_period: 30s

  monitor:
    <<: *skyarm
    profiles: [monitor]
    environment: *env
    command: [/opt/skyarm/bin/monitor, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/monitor.yaml, --startup-timeout, "60",
              --report, /recordings/monitor_report.json]
    volumes:
      - recordings:/recordings
    networks:
      flight: {ipv4_address: 172.28.1.13}
      ground: {ipv4_address: 172.28.2.13}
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
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/deploy/config/bridge.yaml,
              --address, 0.0.0.0, --port, "8765"]
    ports:
      - "127.0.0.1:8765:8765"
    networks:
      flight: {ipv4_address: 172.28.1.14}
      ground: {ipv4_address: 172.28.2.14}
    healthcheck:
      test: ["CMD-SHELL", "grep -qa bridge /proc/1/cmdline"]
      interval: 5s
      timeout: 3s
      retries: 3

  plant:
    <<: *skyarm
    environment: *env
    command: [/opt/skyarm/bin/plant, --mode, realtime, --domain, "${SKYARM_DOMAIN:-0}",
              --scenario, /opt/skyarm/deploy/scenarios/paper.yaml,
              --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
              --participant-profile, skyarm_participant_udp,
              --config, /opt/skyarm/docker/config/plant.yaml, --startup-timeout, "60",
              --duration, "${SKYARM_DURATION:-20}"]
    depends_on: [logger, reference, observer, controller, controller-standby]
    networks:
      flight: {ipv4_address: 172.28.1.10}
      ground: {ipv4_address: 172.28.2.10}
    healthcheck:
      test: [CMD, /opt/skyarm/bin/skyarm, topic, echo, skyarm/plant/status, --count, "1",
             --wait, "5", --domain, "${SKYARM_DOMAIN:-0}",
             --profiles, /opt/skyarm/deploy/qos/skyarm_profiles.docker.xml,
             --participant-profile, skyarm_participant_udp]
      interval: 10s
      timeout: 8s
      retries: 3
      start_period: 30s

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
