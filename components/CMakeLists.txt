# Layer 4: one thin executable per process, wiring the math core to topics (no control math
# here). Each component's node.h is its I/O contract; main.cpp only parses and runs it.
add_library(skyarm_component_common INTERFACE)
target_include_directories(skyarm_component_common INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_component_common INTERFACE
  skyarm_runtime skyarm_convert skyarm_sim skyarm_config skyarm_control skyarm_dynamics
  skyarm_supervision)

foreach(component plant observer controller reference logger)
  add_library(skyarm_${component}_node STATIC ${component}/node.cpp)
  target_link_libraries(skyarm_${component}_node PUBLIC skyarm_component_common)
  add_executable(${component} ${component}/main.cpp)
  target_link_libraries(${component} PRIVATE skyarm_${component}_node)
endforeach()
# The logger records every topic to MCAP through pass-through types (common/recording).
target_link_libraries(skyarm_logger_node PUBLIC skyarm_recording skyarm_loop_records skyarm_mcap skyarm_mcap_schemas)
# The controller's optional latency compensation (docs/algorithm.md §8).
target_sources(skyarm_controller_node PRIVATE controller/compensation.cpp)
# The guarantee monitor process: components/monitor/CMakeLists.txt.
add_subdirectory(monitor)
# The Foxglove WebSocket bridge: components/bridge/CMakeLists.txt.
add_subdirectory(bridge)
