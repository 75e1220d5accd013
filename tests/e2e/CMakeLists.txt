# End-to-end: components as real processes over Fast DDS. Each test uses its own domain id and
# kills its processes even on failure (process_group.h). The tools engineer adds the realtime
# and launcher tests here.
skyarm_add_test(lockstep_e2e_test
  SOURCES lockstep_test.cpp
  LIBS skyarm_sim skyarm_config
  LABELS e2e
  TIMEOUT 900)
# The test runs the component executables: build them first.
add_dependencies(lockstep_e2e_test plant observer controller reference logger)

# Tools engineer: the launcher (integration: real processes, no DDS), launch files (unit), and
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
skyarm_add_test(message_text_test SOURCES message_text_test.cpp LIBS skyarm_dds_tools LABELS unit TIMEOUT 60)

# Latency injection wired into the runtime (--netem / SKYARM_NETEM): the plant's loop latency
# rises by the delay injected on the controller; a bad spec exits 2. Domain ids 70-79.
skyarm_add_test(netem_loop_e2e_test SOURCES netem_loop_test.cpp LABELS e2e TIMEOUT 120 RUN_SERIAL)
add_dependencies(netem_loop_e2e_test plant observer controller reference)
