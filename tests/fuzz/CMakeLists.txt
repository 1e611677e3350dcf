# Fuzzing (label fuzz): libFuzzer targets, built only with -DSKYSWARM_FUZZ=ON and clang (scripts/swarm test
# does that in its sanitizer build). Each runs SKYSWARM_FUZZ_SECONDS from the seed corpus in corpus/, which
# fuzz_make_seeds wrote (it is built in every build, so the seeds can be remade when the IDL changes).
set(SKYSWARM_FUZZ_SCENARIO ${PROJECT_SOURCE_DIR}/scripts/scenarios/forest-3.yaml)
skyswarm_executable(fuzz_make_seeds SOURCES make_seeds.cpp DEPS swarm_dds swarm_common)

if(NOT SKYSWARM_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SKYSWARM_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(SKYSWARM_FUZZ_SECONDS 60 CACHE STRING "How long each fuzz test runs [s]")
add_custom_target(skyswarm_fuzz_targets)

function(skyswarm_fuzzer name)
  cmake_parse_arguments(ARG "" "CORPUS" "SOURCES;DEPS;DEFINITIONS;SEEDS" ${ARGN})
  skyswarm_executable(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS})
  add_dependencies(skyswarm_fuzz_targets ${name})
  # New inputs go to a corpus of the build's own; the seeds in the repository are only read.
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  add_test(NAME Fuzz.${name}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
            sh -c "mkdir -p '${work}' && exec \"$0\" \"$@\"" $<TARGET_FILE:${name}>
            -max_total_time=${SKYSWARM_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/${name}- ${work} ${ARG_SEEDS})
  set_tests_properties(Fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()

skyswarm_fuzzer(fuzz_scenario SOURCES fuzz_scenario.cpp DEPS swarm_common
  SEEDS ${PROJECT_SOURCE_DIR}/scripts/scenarios ${PROJECT_SOURCE_DIR}/tests/data/scenarios)
set(topics clock ground_truth lidar pose path priority trajectory control)
set(index 0)
foreach(topic ${topics})
  skyswarm_fuzzer(fuzz_${topic} SOURCES fuzz_samples.cpp DEPS swarm_agent_node swarm_spy_model swarm_dds
    DEFINITIONS SKYSWARM_FUZZ_TOPIC=${index} SKYSWARM_FUZZ_SCENARIO="${SKYSWARM_FUZZ_SCENARIO}"
    SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${topic})
  math(EXPR index "${index} + 1")
endforeach()
