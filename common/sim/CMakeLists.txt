# The in-process simulator: scenario signals, the §6 closed loop, §7 metrics, CSV/JSON output.
# No DDS, no logging: the oracle for the distributed lockstep run.
add_library(skyarm_sim STATIC signal.cpp reference_track.cpp scenario.cpp closed_loop.cpp metrics.cpp output.cpp record_assembly.cpp plots.cpp)
target_include_directories(skyarm_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_sim PUBLIC skyarm_control skyarm_dynamics nlohmann_json::nlohmann_json)
# plots.cpp runs the plot script from the source tree (absolute path compiled in).
set_source_files_properties(plots.cpp PROPERTIES COMPILE_DEFINITIONS
  SKYARM_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot/plot_run.py")
