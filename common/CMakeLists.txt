# Layer 1, the math core: Eigen only (no DDS, no logging, no clocks).
add_subdirectory(dynamics)
add_subdirectory(control)
# The in-process simulator and YAML configuration (yaml-cpp, no DDS).
add_subdirectory(config)
add_subdirectory(sim)
# Monte Carlo verification and worst-case search over the simulator (no DDS).
add_subdirectory(verify)
# Latency statistics (no dependencies), shared by the monitor core and the runtime.
add_subdirectory(stats)
# The guarantee monitor's checks (no DDS): components/monitor and skyarm recheck.
add_subdirectory(monitor)
# MCAP recording format (writer, reader, ros2msg schemas; libzstd, no DDS).
add_subdirectory(mcap)
# Hot-swap supervision: failover policy and command blend (docs/failover.md; no DDS).
add_subdirectory(supervision)
if(SKYARM_WITH_DDS)
  add_subdirectory(runtime)
  add_subdirectory(convert)
  add_subdirectory(netem)
  add_subdirectory(recording)
endif()
