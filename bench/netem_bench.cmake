# Latency injection (common/netem): caller-side cost of the decorator's send path.
add_executable(bench_netem ${CMAKE_CURRENT_LIST_DIR}/netem_bench.cpp)
target_link_libraries(bench_netem PRIVATE skyarm_netem benchmark::benchmark benchmark::benchmark_main)
target_include_directories(bench_netem PRIVATE ${PROJECT_SOURCE_DIR})
