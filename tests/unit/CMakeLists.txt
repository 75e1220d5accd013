add_subdirectory(dynamics)
add_subdirectory(control)
add_subdirectory(sim)
