# The guarantee monitor's core (docs/monitor.md): deadline accounting, latency statistics, the observer
# and PT-AFTSMC promises with cause attribution, the JSON report. No DDS, no logging: the
# monitor process (components/monitor) and offline re-checks (skyarm recheck) share it.
add_library(skyarm_monitor STATIC monitor.cpp monitor_config.cpp window_series.cpp)
target_include_directories(skyarm_monitor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_monitor PUBLIC skyarm_stats skyarm_config nlohmann_json::nlohmann_json yaml-cpp)
