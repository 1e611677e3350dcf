cmake_minimum_required(VERSION 3.22)
project(skyswarm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(SKYSWARM_WERROR "Treat warnings in the project's own code as errors" ON)
option(SKYSWARM_BUILD_TESTS "Build the tests and benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(SkyswarmTargets)

# Dependencies (all from Debian 12 packages; see scripts/install-deps and docs/dependencies.md).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

# The QoS profile file every process loads (overridable at run time with SWARM_QOS_FILE).
set(SKYSWARM_QOS_FILE ${CMAKE_SOURCE_DIR}/deploy/qos/skyswarm_qos.xml)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(simulator)
add_subdirectory(agent)
add_subdirectory(spy)

if(SKYSWARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
