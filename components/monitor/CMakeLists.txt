# The guarantee monitor process (docs/monitor.md): the DDS side of common/monitor.
add_library(skyarm_monitor_node STATIC node.cpp)
target_link_libraries(skyarm_monitor_node PUBLIC skyarm_component_common skyarm_monitor)
add_executable(monitor main.cpp)
target_link_libraries(monitor PRIVATE skyarm_monitor_node)
