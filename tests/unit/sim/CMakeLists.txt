# The scenario loader, signals, metrics, the in-process closed loop and `skyarm sim`.
skyarm_add_test(sim_config_test SOURCES config_test.cpp
  LIBS skyarm_config LABELS unit TIMEOUT 60)
skyarm_add_test(sim_signal_metrics_test SOURCES signal_metrics_test.cpp
  LIBS skyarm_sim LABELS unit TIMEOUT 60)
skyarm_add_test(sim_closed_loop_test SOURCES closed_loop_test.cpp
  LIBS skyarm_config LABELS unit TIMEOUT 300)
skyarm_add_test(sim_cli_test SOURCES cli_test.cpp
  LIBS skyarm_config LABELS unit TIMEOUT 120)
# The CLI test runs the real binary.
add_dependencies(sim_cli_test skyarm)
skyarm_add_test(sim_closed_loop_delay_test SOURCES closed_loop_delay_test.cpp LIBS skyarm_sim LABELS unit TIMEOUT 300)
skyarm_add_test(sim_sweep_test SOURCES sweep_test.cpp ${PROJECT_SOURCE_DIR}/tools/skyarm/sweep.cpp LIBS nlohmann_json::nlohmann_json LABELS unit TIMEOUT 60)
# Rebuilding a distributed run's records from synthetic samples (no DDS): common/sim/record_assembly.h.
skyarm_add_test(sim_record_assembly_test SOURCES record_assembly_test.cpp LIBS skyarm_sim LABELS unit TIMEOUT 60)
# The flat configuration every process publishes and the plant and monitor compare.
skyarm_add_test(sim_effective_config_test SOURCES effective_config_test.cpp LIBS skyarm_config LABELS unit TIMEOUT 60)
# The one CSV writer (figures at 12 digits, the exact CSV at 17).
skyarm_add_test(sim_csv_output_test SOURCES csv_output_test.cpp LIBS skyarm_sim LABELS unit TIMEOUT 60)
# The reference as trajectory segments and the plant's time base (common/sim/reference_track.h).
skyarm_add_test(sim_reference_track_test SOURCES reference_track_test.cpp LIBS skyarm_sim LABELS unit TIMEOUT 60)
