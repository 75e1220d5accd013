# Messages: fastddsgen runs at build time on every idl/*.idl; its output goes to the build tree
# (${CMAKE_BINARY_DIR}/generated/idl), never the source tree. One library, skyarm_msgs, holds
# the types and their TopicDataTypes. Include them as "idl/skyarm.h" / "idl/skyarmPubSubTypes.h".
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)

set(SKYARM_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/skyarm.idl)
set(SKYARM_GEN_ROOT ${CMAKE_BINARY_DIR}/generated)
set(SKYARM_GEN_DIR ${SKYARM_GEN_ROOT}/idl)

set(skyarm_msgs_sources)
foreach(idl ${SKYARM_IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  set(outputs
    ${SKYARM_GEN_DIR}/${stem}.h
    ${SKYARM_GEN_DIR}/${stem}.cxx
    ${SKYARM_GEN_DIR}/${stem}PubSubTypes.h
    ${SKYARM_GEN_DIR}/${stem}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${SKYARM_GEN_DIR}
    COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -cs -d ${SKYARM_GEN_DIR} ${idl}
    DEPENDS ${idl}
    WORKING_DIRECTORY ${SKYARM_GEN_DIR}
    COMMENT "fastddsgen ${stem}.idl"
    VERBATIM)
  list(APPEND skyarm_msgs_sources ${outputs})
endforeach()

add_library(skyarm_msgs ${skyarm_msgs_sources})
# Generated code is not ours to lint.
set_source_files_properties(${skyarm_msgs_sources} PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(skyarm_msgs PUBLIC ${SKYARM_GEN_ROOT} ${SKYARM_GEN_DIR})
target_link_libraries(skyarm_msgs PUBLIC fastrtps fastcdr)
