# MCAP writer/reader (mcap.h): plain C++, libzstd (chunk compression) and zlib (CRC-32), both
# from Debian (libzstd-dev, zlib1g-dev); no Fast DDS, no spdlog. skyarm_mcap_schemas: the ROS 2 msg schemas of every SkyArm type, generated at build
# time from idl/skyarm.idl by tools/mcap/idl_to_ros2msg.py (so they never drift from the IDL).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(SKYARM_ZSTD QUIET IMPORTED_TARGET GLOBAL libzstd)
endif()
if(TARGET PkgConfig::SKYARM_ZSTD)
  set(SKYARM_ZSTD_LIB PkgConfig::SKYARM_ZSTD)
else()
  find_library(SKYARM_ZSTD_LIB zstd REQUIRED)
endif()
find_package(ZLIB REQUIRED)

# The reader and writer sources, listed once: the fuzz test compiles its own
# AddressSanitizer-instrumented copy of them (tests/unit/mcap).
set(SKYARM_MCAP_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/format.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/writer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reader.cpp
  CACHE INTERNAL "skyarm_mcap sources")
set(SKYARM_MCAP_LIBS ${SKYARM_ZSTD_LIB} ${ZLIB_LIBRARIES} CACHE INTERNAL "the libraries skyarm_mcap links")

add_library(skyarm_mcap STATIC ${SKYARM_MCAP_SOURCES})
target_include_directories(skyarm_mcap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_mcap PUBLIC ${SKYARM_MCAP_LIBS})

find_program(SKYARM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SKYARM_PYTHON3)
  find_program(SKYARM_PYTHON3 python3 REQUIRED)
endif()
set(SKYARM_IDL_TO_ROS2MSG ${PROJECT_SOURCE_DIR}/tools/mcap/idl_to_ros2msg.py CACHE INTERNAL "")
set(schemas_cpp ${CMAKE_BINARY_DIR}/generated/mcap/skyarm_schemas.cpp)
add_custom_command(
  OUTPUT ${schemas_cpp}
  COMMAND ${SKYARM_PYTHON3} ${SKYARM_IDL_TO_ROS2MSG} --schemas-cpp ${schemas_cpp} ${PROJECT_SOURCE_DIR}/idl/skyarm.idl
  DEPENDS ${SKYARM_IDL_TO_ROS2MSG} ${PROJECT_SOURCE_DIR}/idl/skyarm.idl
  COMMENT "ros2msg schemas from skyarm.idl"
  VERBATIM)
add_library(skyarm_mcap_schemas STATIC ${schemas_cpp} ${CMAKE_CURRENT_SOURCE_DIR}/schemas.cpp)
target_include_directories(skyarm_mcap_schemas PUBLIC ${PROJECT_SOURCE_DIR})
