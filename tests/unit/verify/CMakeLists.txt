# `skyarm verify`: the batch engine (common/verify) and the command line end to end.
skyarm_add_test(verify_test SOURCES verify_test.cpp LIBS skyarm_verify LABELS unit TIMEOUT 120)
skyarm_add_test(verify_cli_test SOURCES verify_cli_test.cpp
  LIBS skyarm_verify nlohmann_json::nlohmann_json LABELS e2e TIMEOUT 180)
# The CLI test runs the real binary.
add_dependencies(verify_cli_test skyarm)
