# skyarm_add_test(<name> SOURCES <files> LIBS <targets> LABELS <unit|integration|e2e> [TIMEOUT s]
#                 [RUN_SERIAL])
# One executable per test file group; every GoogleTest case becomes a CTest test carrying the
# labels, so `ctest -L unit` runs a slice. RUN_SERIAL: the cases run with no other test beside
# them (realtime loops on a 2-core machine, whose results depend on the CPU they get).
function(skyarm_add_test name)
  cmake_parse_arguments(T "RUN_SERIAL" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    SKYARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SKYARM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(serial FALSE)
  if(T_RUN_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT} RUN_SERIAL ${serial}
    DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(unit)
if(SKYARM_WITH_DDS)
  add_subdirectory(integration)
  add_subdirectory(e2e)
  add_subdirectory(interop)  # our MCAP files read by independent readers (Node.js, npm)
endif()
