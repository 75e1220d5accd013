# Bridge e2e (label e2e): a real Foxglove WebSocket client (@foxglove/ws-protocol over `ws`,
# decoding with @foxglove/rosmsg2-serialization) against the bridge during a recorded lockstep
# run, checked against the recording; misbehaving and slow clients; `skyarm play` through the
# bridge. The first test installs the npm packages (npm ci from package-lock.json, into the
# build tree) and is a CTest fixture of the other.
set(node_dir ${CMAKE_BINARY_DIR}/interop/bridge)
set(driver ${CMAKE_CURRENT_SOURCE_DIR}/run_bridge.sh)
add_test(NAME bridge_e2e_npm_ci
  COMMAND bash ${driver} npm-ci ${node_dir} ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(bridge_e2e_npm_ci PROPERTIES
  LABELS e2e TIMEOUT 300 FIXTURES_SETUP bridge_e2e_npm RESOURCE_LOCK bridge_e2e_npm_dir)
add_test(NAME bridge_e2e_foxglove_client
  COMMAND bash ${driver} run ${node_dir} ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} 3)
set_tests_properties(bridge_e2e_foxglove_client PROPERTIES
  LABELS e2e TIMEOUT 300 FIXTURES_REQUIRED bridge_e2e_npm)
add_test(NAME bridge_e2e_secured
  COMMAND bash ${driver} secured ${node_dir} ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} 3)
set_tests_properties(bridge_e2e_secured PROPERTIES
  LABELS e2e TIMEOUT 420 FIXTURES_REQUIRED bridge_e2e_npm RUN_SERIAL TRUE)
