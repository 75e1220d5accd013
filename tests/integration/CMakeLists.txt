# Real Fast DDS, in one process: every message type round-trips, deadline-missed callbacks
# fire on both sides, the profiles file says what topics.h and the docs say. Each test uses
# its own domain id (derived from the process id) so parallel runs do not cross-talk.
skyarm_add_test(dds_integration_test
  SOURCES dds_roundtrip_test.cpp profiles_test.cpp runtime_test.cpp
  LIBS skyarm_runtime skyarm_convert skyarm_recording
  LABELS integration
  TIMEOUT 120)
add_subdirectory(netem)
# docker/ without a Docker engine: docker-compose config, every service's command through --check, Dockerfile lint.
add_test(NAME docker_config_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docker_config_test.py --source ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR})
set_tests_properties(docker_config_test PROPERTIES LABELS integration TIMEOUT 300)

# Realtime execution options: no DDS participant, but the runtime library (label unit).
skyarm_add_test(scheduling_test
  SOURCES scheduling_test.cpp
  LIBS skyarm_runtime
  LABELS unit
  TIMEOUT 30)
