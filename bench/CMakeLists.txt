# Google Benchmark harnesses. Results and the commands that produce them: bench/RESULTS.md.
add_executable(bench_math_core dynamics_bench.cpp control_bench.cpp sim_bench.cpp)
target_link_libraries(bench_math_core PRIVATE skyarm_sim benchmark::benchmark benchmark::benchmark_main)
target_include_directories(bench_math_core PRIVATE ${PROJECT_SOURCE_DIR})

