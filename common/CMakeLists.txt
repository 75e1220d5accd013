# Layer 1, the math core: Eigen only (no DDS, no logging, no clocks).
add_subdirectory(dynamics)
add_subdirectory(control)
# The in-process simulator and YAML configuration (yaml-cpp, no DDS).
add_subdirectory(config)
add_subdirectory(sim)
if(SKYARM_WITH_DDS)
  add_subdirectory(runtime)
  add_subdirectory(convert)
  add_subdirectory(netem)
endif()
