# Layer 1, the math core: Eigen only (no DDS, no logging, no clocks).
add_subdirectory(dynamics)
add_subdirectory(control)
# The in-process simulator and YAML configuration (yaml-cpp, no DDS).
add_subdirectory(config)
add_subdirectory(sim)
