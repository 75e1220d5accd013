# The `skyarm` command line. Subcommands live in their own files and register themselves on
# the CLI11 app (commands.h); DDS subcommands only exist when SKYARM_WITH_DDS is ON.
add_executable(skyarm main.cpp sim_command.cpp)
target_link_libraries(skyarm PRIVATE skyarm_sim skyarm_config CLI11::CLI11)
target_sources(skyarm PRIVATE info_command.cpp)  # skyarm info, skyarm export
target_link_libraries(skyarm PRIVATE skyarm_mcap_info $<$<BOOL:${SKYARM_WITH_DDS}>:skyarm_mcap_export>
  $<$<BOOL:${SKYARM_WITH_DDS}>:skyarm_mcap_export_run>)
target_include_directories(skyarm PRIVATE ${PROJECT_SOURCE_DIR})
# skyarm verify (no DDS): the batch engine is common/verify; plots by tools/plot/plot_verify.py.
target_sources(skyarm PRIVATE verify_command.cpp)
target_link_libraries(skyarm PRIVATE skyarm_verify)
set_source_files_properties(verify_command.cpp PROPERTIES COMPILE_DEFINITIONS
  SKYARM_VERIFY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot/plot_verify.py")
if(SKYARM_WITH_DDS)
  target_sources(skyarm PRIVATE dds_commands.cpp)
  target_link_libraries(skyarm PRIVATE skyarm_runtime)
  target_compile_definitions(skyarm PRIVATE SKYARM_WITH_DDS=1)
endif()

# The launcher (no DDS: plain POSIX + yaml-cpp) and the DDS inspection tools.
# skyarm_launch and skyarm_dds_tools are libraries so tests and bench/ can reuse them.
if(SKYARM_WITH_DDS)
  add_library(skyarm_launch STATIC launch_file.cpp launcher.cpp)
  target_include_directories(skyarm_launch PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(skyarm_launch PUBLIC yaml-cpp skyarm_config)
  add_library(skyarm_dds_tools STATIC message_text.cpp)
  target_include_directories(skyarm_dds_tools PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(skyarm_dds_tools PUBLIC skyarm_runtime skyarm_msgs CLI11::CLI11)
  target_sources(skyarm PRIVATE topic_commands.cpp)
  target_sources(skyarm PRIVATE switch_command.cpp)  # skyarm switch (hot swap)
  target_sources(skyarm PRIVATE keystore_command.cpp)  # skyarm keystore (DDS Security)
  target_sources(skyarm PRIVATE record_commands.cpp)  # skyarm play, replay, recheck
  target_sources(skyarm PRIVATE sweep_command.cpp sweep.cpp)  # skyarm sweep (latency budget)
  target_sources(skyarm PRIVATE bridge_command.cpp)  # skyarm bridge: runs components/bridge
  target_link_libraries(skyarm PRIVATE skyarm_logger_node skyarm_mcap skyarm_monitor)
  target_link_libraries(skyarm PRIVATE skyarm_launch skyarm_dds_tools)
endif()
