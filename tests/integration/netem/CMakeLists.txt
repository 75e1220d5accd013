# Latency injection (common/netem): the spec parser (unit) and the decorator measured through
# real Fast DDS participants in one process (integration, domains 150..169).
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)
set(NETEM_TEST_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(NETEM_TEST_GEN
  ${NETEM_TEST_GEN_DIR}/netem_probe.h ${NETEM_TEST_GEN_DIR}/netem_probe.cxx
  ${NETEM_TEST_GEN_DIR}/netem_probePubSubTypes.h ${NETEM_TEST_GEN_DIR}/netem_probePubSubTypes.cxx)
add_custom_command(
  OUTPUT ${NETEM_TEST_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${NETEM_TEST_GEN_DIR}
  COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -cs -d ${NETEM_TEST_GEN_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/netem_probe.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/netem_probe.idl
  WORKING_DIRECTORY ${NETEM_TEST_GEN_DIR}
  COMMENT "fastddsgen netem_probe.idl"
  VERBATIM)
add_library(skyarm_netem_test_msgs STATIC ${NETEM_TEST_GEN})
set_source_files_properties(${NETEM_TEST_GEN} PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(skyarm_netem_test_msgs PUBLIC ${NETEM_TEST_GEN_DIR})
target_link_libraries(skyarm_netem_test_msgs PUBLIC fastrtps fastcdr)

skyarm_add_test(netem_config_test
  SOURCES netem_config_test.cpp
  LIBS skyarm_netem
  LABELS unit
  TIMEOUT 30)

skyarm_add_test(netem_transport_test
  SOURCES netem_transport_test.cpp
  LIBS skyarm_netem skyarm_netem_test_msgs
  LABELS integration
  TIMEOUT 60)
