# Google Benchmark harnesses. Results and the commands that produce them: bench/RESULTS.md.
add_executable(bench_math_core dynamics_bench.cpp control_bench.cpp sim_bench.cpp)
target_link_libraries(bench_math_core PRIVATE skyarm_sim benchmark::benchmark benchmark::benchmark_main)
target_include_directories(bench_math_core PRIVATE ${PROJECT_SOURCE_DIR})

# The loop-latency baseline (bare Fast DDS ping-pong with the loop's hops,
# types and QoS) and the probe of the real plant's measurement; run by bench/loop_latency.sh.
if(SKYARM_WITH_DDS)
  add_executable(bench_loop_pingpong loop_pingpong.cpp)
  target_link_libraries(bench_loop_pingpong PRIVATE skyarm_dds_tools skyarm_runtime skyarm_msgs CLI11::CLI11)
  target_include_directories(bench_loop_pingpong PRIVATE ${PROJECT_SOURCE_DIR})
endif()

# The latency-injection decorator's send-path cost.
if(SKYARM_WITH_DDS)
  include(netem_bench.cmake)
endif()

# The MCAP writer/reader cost.
include(mcap_bench.cmake)

# The bare-subscriber baseline of the recorder's CPU benchmark (recorder_bench.sh).
if(SKYARM_WITH_DDS)
  add_executable(bench_recorder_baseline recorder_bench.cpp)
  target_link_libraries(bench_recorder_baseline PRIVATE skyarm_logger_node CLI11::CLI11)
endif()
