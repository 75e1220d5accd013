# The `skyarm` command line. Subcommands live in their own files and register themselves on
# the CLI11 app (commands.h); DDS subcommands only exist when SKYARM_WITH_DDS is ON.
add_executable(skyarm main.cpp sim_command.cpp)
target_link_libraries(skyarm PRIVATE skyarm_sim skyarm_config CLI11::CLI11)
target_include_directories(skyarm PRIVATE ${PROJECT_SOURCE_DIR})
# `skyarm sim` runs the plot script from the source tree (absolute path compiled in).
target_compile_definitions(skyarm PRIVATE
  SKYARM_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot/plot_run.py")

