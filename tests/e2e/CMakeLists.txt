# End-to-end: components as real processes over Fast DDS. Each test uses its own domain id and
# kills its processes even on failure (process_group.h).
skyarm_add_test(lockstep_e2e_test
  SOURCES lockstep_test.cpp
  LIBS skyarm_sim skyarm_config
  LABELS e2e
  TIMEOUT 900)
# The test runs the component executables: build them first.
add_dependencies(lockstep_e2e_test plant observer controller reference logger)

# The launcher (integration: real processes, no DDS), launch files (unit), and
# the realtime distributed run (e2e). Every DDS test takes its domain from
# tests/common/test_domain.h (an flock per id), so parallel tests never share one.
skyarm_add_test(launch_file_test SOURCES launch_file_test.cpp LIBS skyarm_launch LABELS unit TIMEOUT 60)
add_dependencies(launch_file_test plant observer controller reference logger)
skyarm_add_test(launcher_test SOURCES launcher_test.cpp LABELS integration TIMEOUT 120)
add_dependencies(launcher_test skyarm)
skyarm_add_test(distributed_realtime_test SOURCES distributed_realtime_test.cpp
  LIBS nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 300 RUN_SERIAL)
add_dependencies(distributed_realtime_test skyarm plant observer controller reference logger)

skyarm_add_test(plant_faults_e2e_test
  SOURCES plant_faults_test.cpp
  LIBS skyarm_runtime
  LABELS e2e
  TIMEOUT 300)
add_dependencies(plant_faults_e2e_test plant)
# Lockstep's repair of a missed sample: the plant republishes, every stage resends its answer.
skyarm_add_test(lockstep_republish_e2e_test
  SOURCES lockstep_republish_test.cpp
  LIBS skyarm_runtime skyarm_convert
  LABELS e2e
  TIMEOUT 300)
add_dependencies(lockstep_republish_e2e_test plant reference observer controller)
skyarm_add_test(message_text_test SOURCES message_text_test.cpp LIBS skyarm_dds_tools LABELS unit TIMEOUT 60)

# Latency injection wired into the runtime (--netem / SKYARM_NETEM): the plant's loop latency
# rises by the delay injected on the controller; a bad spec exits 2. Domain ids 70-79.
skyarm_add_test(netem_loop_e2e_test SOURCES netem_loop_test.cpp LABELS e2e TIMEOUT 120 RUN_SERIAL)
add_dependencies(netem_loop_e2e_test plant observer controller reference)

# Several hosts on one machine: deploy/netns/skyarm-netns.sh, network namespaces + veth.
skyarm_add_test(multihost_e2e_test SOURCES multihost_test.cpp LIBS nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 120 RUN_SERIAL)
add_dependencies(multihost_e2e_test plant observer controller reference logger monitor)
# Hot swap (docs/failover.md): switch, SIGKILL failover, SIGSTOP/SIGCONT, bumpless vs no-shadow.
skyarm_add_test(hotswap_e2e_test SOURCES hotswap_test.cpp LIBS skyarm_runtime skyarm_config skyarm_sim
  LABELS e2e TIMEOUT 300 RUN_SERIAL)
add_dependencies(hotswap_e2e_test skyarm plant observer controller reference monitor logger)

# DDS Security (docs/security.md): secured lockstep loop, intruders against a realtime plant, bad
# credentials refuse to start. Keystores from `skyarm keystore create`; the intruder case runs
# a realtime plant (RUN_SERIAL). About 1-2 min.
find_package(OpenSSL REQUIRED)
skyarm_add_test(security_e2e_test SOURCES security_test.cpp
  LIBS skyarm_runtime skyarm_sim skyarm_config OpenSSL::Crypto LABELS e2e TIMEOUT 300 RUN_SERIAL)
add_dependencies(security_e2e_test skyarm plant observer controller reference logger)
# Guarantee monitor (docs/monitor.md): promises held / broken by latency, SIGSTOP deadline alarms, start watchdog.
skyarm_add_test(monitor_e2e_test SOURCES monitor_test.cpp LIBS skyarm_runtime nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 180 RUN_SERIAL)
add_dependencies(monitor_e2e_test plant observer controller reference monitor)
# The demo launch re-checked: recording from step 0, recheck = live, partial files, Ctrl-C outputs.
skyarm_add_test(demo_recheck_e2e_test SOURCES demo_recheck_test.cpp
  LIBS skyarm_logger_node skyarm_mcap nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 300 RUN_SERIAL)
add_dependencies(demo_recheck_e2e_test skyarm plant observer controller reference logger monitor)
add_dependencies(launch_file_test monitor)  # the shipped launch files start the monitor
# The compose file's networks (two bridges, the router, routes, initial peers) emulated with namespaces: the loop runs across them.
add_test(NAME docker_compose_netns_e2e COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/docker/compose-netns.py --build ${PROJECT_BINARY_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/compose-netns --duration 4 --netem delay=2ms --domain auto)
set_tests_properties(docker_compose_netns_e2e PROPERTIES LABELS e2e TIMEOUT 120 RUN_SERIAL TRUE SKIP_RETURN_CODE 3)
# Latency sweep: `skyarm sweep`, two short realtime runs on the round trip.
skyarm_add_test(sweep_e2e_test SOURCES sweep_test.cpp LABELS e2e TIMEOUT 150 RUN_SERIAL)
add_dependencies(sweep_e2e_test skyarm plant observer controller reference logger monitor)

# The recorder: MCAP recording, play, controller replay, crash safety (lockstep runs).
skyarm_add_test(recorder_e2e_test SOURCES recorder_test.cpp
  LIBS skyarm_logger_node skyarm_mcap nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 600)
add_dependencies(recorder_e2e_test skyarm plant observer controller reference logger)
# Issue 6: the logger process on a full disk (a tmpfs in a private mount namespace; skips unless root).
skyarm_add_test(recorder_disk_full_e2e_test SOURCES recorder_disk_full_test.cpp
  LIBS skyarm_logger_node skyarm_mcap nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 120)
add_dependencies(recorder_disk_full_e2e_test skyarm plant observer controller reference logger)
# `skyarm export` rebuilds the simulator's outputs from a recording (tools/mcap/export_run.h):
# a 2 s lockstep run recorded, exported, compared with the logger's own CSV; synthetic files.
skyarm_add_test(export_run_e2e_test SOURCES export_run_test.cpp
  LIBS skyarm_logger_node skyarm_mcap nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 300)
add_dependencies(export_run_e2e_test skyarm plant observer controller reference logger)

# Bad command-line and environment input, and the ROS 2 spellings accepted on purpose.
skyarm_add_test(cli_input_test SOURCES cli_input_test.cpp LABELS integration TIMEOUT 120)
# `skyarm launch demo.yaml --print` checks every executable the demo starts: build them first.
add_dependencies(cli_input_test skyarm plant observer reference controller monitor logger)

# The bridge reads DDS on demand: no client, no reader; a subscription creates it, data flows.
skyarm_add_test(bridge_demand_e2e_test SOURCES bridge_demand_test.cpp
  LIBS skyarm_runtime skyarm_recording nlohmann_json::nlohmann_json Threads::Threads LABELS e2e TIMEOUT 180)
target_include_directories(bridge_demand_e2e_test SYSTEM PRIVATE ${SKYARM_WEBSOCKETPP_INCLUDE} ${SKYARM_ASIO_INCLUDE})
target_compile_definitions(bridge_demand_e2e_test PRIVATE ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)
add_dependencies(bridge_demand_e2e_test bridge)

# The Foxglove bridge's DDS Security identity: reads every topic, may publish none.
skyarm_add_test(bridge_security_e2e_test SOURCES bridge_security_test.cpp
  LIBS skyarm_runtime skyarm_recording OpenSSL::Crypto LABELS e2e TIMEOUT 120)
add_dependencies(bridge_security_e2e_test skyarm bridge)
add_dependencies(launch_file_test bridge)  # demo.yaml with --set bridge=true

# The compose demo on a real Docker engine (docker/README.md): the image from this build's
# executables, the run, the failover after `docker-compose stop controller`, the promise and the
# recording. Label docker only (not e2e): it needs an engine, which the test starts where it can
# (root, docker.io installed); skipped, saying why, where it cannot. Serial: the compose
# networks have fixed subnets, and a realtime loop beside other realtime tests on two cores
# would measure the neighbours.
add_test(NAME docker_demo_e2e
         COMMAND ${PROJECT_SOURCE_DIR}/tests/e2e/docker_demo_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} auto)
set_tests_properties(docker_demo_e2e PROPERTIES LABELS docker TIMEOUT 900 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
# Configuration consistency: a controller on another h or Tc2 is refused by the plant (exit 2,
# the keys named) or, under `warn`, flown and reported by the monitor.
skyarm_add_test(config_consistency_e2e_test SOURCES config_consistency_test.cpp
  LIBS nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 400)
add_dependencies(config_consistency_e2e_test plant observer controller reference monitor)
