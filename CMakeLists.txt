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
# The sanitizer build (scripts/swarm test makes one in build-sanitize/ with clang): everything compiled with
# AddressSanitizer and UndefinedBehaviorSanitizer, any finding fatal; SKYSWARM_FUZZ adds the libFuzzer targets.
option(SKYSWARM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SKYSWARM_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(SKYSWARM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(SkyswarmTargets)

# Dependencies (all from Debian 12 packages; see scripts/install-deps and docs/dependencies.md).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(OpenSSL REQUIRED)  # DDS Security: the credentials are checked before Fast DDS sees them
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(zstd REQUIRED)  # the recorder's MCAP chunks
find_program(FASTDDSGEN fastddsgen REQUIRED)

# Data the binaries find relative to themselves (common/core/paths.hpp): <prefix>/share/skyswarm, laid out the
# same in the build tree (copied on every build, so an edited QoS file or scenario takes effect) and in an
# install (cmake --install build --prefix P).
set(SKYSWARM_SHARE_FILES
  deploy/qos/skyswarm_qos.xml qos/skyswarm_qos.xml
  scripts/plot_mission.py plot_mission.py
  scripts/plot_tick.py plot_tick.py
  scripts/make-certs make-certs)
file(GLOB SKYSWARM_SCENARIOS RELATIVE ${CMAKE_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scripts/scenarios/*.yaml)
set(SKYSWARM_SHARE_COPIES)
set(SKYSWARM_SHARE_DIR ${CMAKE_BINARY_DIR}/share/skyswarm)
foreach(scenario ${SKYSWARM_SCENARIOS})
  get_filename_component(name ${scenario} NAME)
  list(APPEND SKYSWARM_SHARE_FILES ${scenario} scenarios/${name})
endforeach()
while(SKYSWARM_SHARE_FILES)
  list(POP_FRONT SKYSWARM_SHARE_FILES source destination)
  add_custom_command(OUTPUT ${SKYSWARM_SHARE_DIR}/${destination}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_SOURCE_DIR}/${source} ${SKYSWARM_SHARE_DIR}/${destination}
    DEPENDS ${CMAKE_SOURCE_DIR}/${source})
  list(APPEND SKYSWARM_SHARE_COPIES ${SKYSWARM_SHARE_DIR}/${destination})
  get_filename_component(install_dir share/skyswarm/${destination} DIRECTORY)
  install(FILES ${source} DESTINATION ${install_dir})
endwhile()
add_custom_target(skyswarm_share ALL DEPENDS ${SKYSWARM_SHARE_COPIES})

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(simulator)
add_subdirectory(agent)
add_subdirectory(launch)
add_subdirectory(spy)
add_subdirectory(view)
install(TARGETS swarm-world swarm-agent swarm-launch swarm-spy swarm-view RUNTIME DESTINATION bin)

if(SKYSWARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
