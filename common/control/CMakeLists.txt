# Observer, adaptive gain, FTSMC, AFTSMC and PT-AFTSMC (docs/algorithm.md §3-§6). Eigen only.
add_library(skyarm_control STATIC
  params.cpp
  observer.cpp
  adaptive_gain.cpp
  controllers.cpp
  latency_compensation.cpp)
target_include_directories(skyarm_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_control PUBLIC skyarm_dynamics)
