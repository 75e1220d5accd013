# Real Fast DDS, in one process: every message type round-trips, deadline-missed callbacks
# fire on both sides, the profiles file says what topics.h and the docs say. Each test uses
# its own domain id (derived from the process id) so parallel runs do not cross-talk.
skyarm_add_test(dds_integration_test
  SOURCES dds_roundtrip_test.cpp profiles_test.cpp runtime_test.cpp
  LIBS skyarm_runtime skyarm_convert
  LABELS integration
  TIMEOUT 120)
add_subdirectory(netem)
