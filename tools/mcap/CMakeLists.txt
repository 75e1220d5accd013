# MCAP tools: `skyarm info` (skyarm_mcap_info, no DDS), `skyarm export`
# (skyarm_mcap_export: CDR payloads decoded by the fastddsgen types), fixture fillers for tests
# (skyarm_mcap_fill). Decoders and fillers are generated from idl/skyarm.idl at build time by
# idl_to_ros2msg.py, like the schemas (common/mcap/CMakeLists.txt).
set(SKYARM_MCAP_INFO_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/info.cpp CACHE INTERNAL "skyarm_mcap_info sources")
add_library(skyarm_mcap_info STATIC ${SKYARM_MCAP_INFO_SOURCES})
target_include_directories(skyarm_mcap_info PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_mcap_info PUBLIC skyarm_mcap)

if(SKYARM_WITH_DDS)
  set(gen ${CMAKE_BINARY_DIR}/generated/mcap)
  foreach(kind export fill)
    add_custom_command(
      OUTPUT ${gen}/skyarm_${kind}.cpp
      COMMAND ${SKYARM_PYTHON3} ${SKYARM_IDL_TO_ROS2MSG} --${kind}-cpp ${gen}/skyarm_${kind}.cpp
              ${PROJECT_SOURCE_DIR}/idl/skyarm.idl
      DEPENDS ${SKYARM_IDL_TO_ROS2MSG} ${PROJECT_SOURCE_DIR}/idl/skyarm.idl
      COMMENT "MCAP ${kind} code from skyarm.idl"
      VERBATIM)
  endforeach()
  # The generated decoders, as a source list the ASan fuzz test compiles again.
  set(SKYARM_MCAP_EXPORT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/export.cpp ${gen}/skyarm_export.cpp
      CACHE INTERNAL "skyarm_mcap_export sources")
  add_library(skyarm_mcap_export STATIC ${SKYARM_MCAP_EXPORT_SOURCES})
  target_include_directories(skyarm_mcap_export PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(skyarm_mcap_export PUBLIC skyarm_mcap skyarm_msgs)
  # The simulator's outputs from a recorded loop (export_run.h): the recorder's own assembly.
  add_library(skyarm_mcap_export_run STATIC ${CMAKE_CURRENT_SOURCE_DIR}/export_run.cpp)
  target_link_libraries(skyarm_mcap_export_run PUBLIC skyarm_mcap skyarm_loop_records)
  add_library(skyarm_mcap_fill STATIC ${gen}/skyarm_fill.cpp)
  target_include_directories(skyarm_mcap_fill PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(skyarm_mcap_fill PUBLIC skyarm_msgs)
endif()
