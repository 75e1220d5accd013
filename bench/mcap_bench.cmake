# MCAP writer/reader cost per message against a buffer-append baseline.
if(SKYARM_WITH_DDS)
  add_executable(bench_mcap ${CMAKE_CURRENT_SOURCE_DIR}/mcap_bench.cpp)
  target_link_libraries(bench_mcap PRIVATE skyarm_mcap skyarm_mcap_fill benchmark::benchmark)
  target_include_directories(bench_mcap PRIVATE ${PROJECT_SOURCE_DIR})
endif()
