# Latency statistics (stats::LatencyHistogram): plain C++, no dependencies; the runtime, the
# guarantee monitor's core and the tools share it.
add_library(skyarm_stats STATIC latency_histogram.cpp)
target_include_directories(skyarm_stats PUBLIC ${PROJECT_SOURCE_DIR})
