find_package(GTest REQUIRED)
include(GoogleTest)

# Test helpers: a private DDS domain per test process, paths of test data.
skyswarm_library(swarm_test_support
  SOURCES support/test_domain.cpp
  DEPS swarm_common)
target_compile_definitions(swarm_test_support PUBLIC
  SKYSWARM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SKYSWARM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  SKYSWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# skyswarm_test(name SOURCES ... DEPS ...): one GoogleTest executable, each TEST its own ctest entry.
function(skyswarm_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  skyswarm_executable(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS} swarm_test_support GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS "${ARG_LABELS}")
endfunction()

skyswarm_test(test_scenario SOURCES common/test_scenario.cpp DEPS swarm_common LABELS unit)
skyswarm_test(test_config SOURCES common/test_config.cpp DEPS swarm_common LABELS unit)
skyswarm_test(test_idl_roundtrip SOURCES common/test_idl_roundtrip.cpp DEPS swarm_dds LABELS unit)
skyswarm_test(test_dds SOURCES common/test_dds.cpp DEPS swarm_dds LABELS dds)

# The second process of the DDS tests.
skyswarm_executable(swarm_test_peer SOURCES common/dds_peer.cpp DEPS swarm_dds swarm_test_support)
add_dependencies(test_dds swarm_test_peer)

skyswarm_test(test_physics SOURCES simulator/test_physics.cpp DEPS swarm_sim LABELS unit)
skyswarm_test(test_lidar SOURCES simulator/test_lidar.cpp DEPS swarm_sim LABELS unit)
