cmake_minimum_required(VERSION 3.22)
project(skyarm VERSION 0.1.0 LANGUAGES CXX)

# SKYARM_WITH_DDS=OFF builds the math core, the in-process simulator and their tests with no
# Fast DDS at all, so the layering stays honest (CI builds both ways).
option(SKYARM_WITH_DDS "Build the Fast DDS messages, runtime and components" ON)
option(SKYARM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SKYARM_BUILD_BENCH "Build the Google Benchmark harnesses" ON)
option(SKYARM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(SKYARM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
if(SKYARM_WITH_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
endif()

# Where the executables land, so tests and scripts can find them without guessing.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_subdirectory(common)
if(SKYARM_WITH_DDS)
  add_subdirectory(idl)
  add_subdirectory(components)
endif()
add_subdirectory(tools)

if(SKYARM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(SKYARM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
