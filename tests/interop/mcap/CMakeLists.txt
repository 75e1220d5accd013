# MCAP interop (label integration): files our C++ writer made, read by @mcap/core and decoded
# by @foxglove/rosmsg2-serialization with the file's ros2msg schemas, must equal `skyarm export`.
# The first test installs the npm packages (npm ci from package-lock.json, into the build tree)
# and is a CTest fixture of the others; no node on the machine is a failure with a message.
add_executable(mcap_interop_fixture write_fixture.cpp)
target_link_libraries(mcap_interop_fixture PRIVATE skyarm_mcap skyarm_mcap_schemas skyarm_mcap_fill)
target_include_directories(mcap_interop_fixture PRIVATE ${PROJECT_SOURCE_DIR})

set(node_dir ${CMAKE_BINARY_DIR}/interop/mcap)
set(driver ${CMAKE_CURRENT_SOURCE_DIR}/run_interop.sh)
add_test(NAME mcap_interop_npm_ci
  COMMAND bash ${driver} npm-ci ${node_dir} ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(mcap_interop_npm_ci PROPERTIES
  LABELS integration TIMEOUT 300 FIXTURES_SETUP mcap_interop_npm RESOURCE_LOCK mcap_interop_npm_dir)
foreach(variant closed_none closed_zstd partial_zstd)
  add_test(NAME mcap_interop_${variant}
    COMMAND bash ${driver} check ${node_dir} $<TARGET_FILE:mcap_interop_fixture>
            ${CMAKE_BINARY_DIR}/bin/skyarm ${variant})
  set_tests_properties(mcap_interop_${variant} PROPERTIES
    LABELS integration TIMEOUT 180 FIXTURES_REQUIRED mcap_interop_npm)
endforeach()

# A real recording: the lockstep loop's recorder (components/logger --mcap) for 1.5 s of the
# paper scenario, read and decoded independently and compared with `skyarm export`.
add_test(NAME mcap_interop_recorded_run
  COMMAND bash ${driver} record ${node_dir} ${CMAKE_BINARY_DIR}/bin/skyarm ${PROJECT_SOURCE_DIR} 1.5)
set_tests_properties(mcap_interop_recorded_run PROPERTIES
  LABELS integration TIMEOUT 300 FIXTURES_REQUIRED mcap_interop_npm)
