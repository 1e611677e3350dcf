# Benchmarks: built with the tests, run by `scripts/swarm bench`, never asserted in ctest.
find_package(benchmark REQUIRED)

function(skyswarm_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  skyswarm_executable(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE SKYSWARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

skyswarm_benchmark(bench_world SOURCES bench_world.cpp DEPS swarm_sim)
skyswarm_benchmark(bench_mapping SOURCES bench_mapping.cpp DEPS swarm_mapping swarm_sim)
skyswarm_benchmark(bench_front_end SOURCES bench_front_end.cpp DEPS swarm_front_end swarm_test_ompl)
skyswarm_benchmark(bench_back_end SOURCES bench_back_end.cpp DEPS swarm_back_end)
# Whole missions through seeded forests with swarm-launch (minutes; prints the path-efficiency table).
skyswarm_benchmark(bench_forest SOURCES bench_forest.cpp DEPS swarm_common nlohmann_json::nlohmann_json)
add_dependencies(bench_forest swarm-launch)
# What DDS Security costs: round trips between two processes and the CPU per tick of missions, plain and secure.
skyswarm_benchmark(bench_security SOURCES bench_security.cpp DEPS swarm_dds swarm_common nlohmann_json::nlohmann_json)
add_dependencies(bench_security swarm-launch)
# What watching costs: swarm-view's CPU and its ground-truth-to-frame latency at 16 vehicles, with 1 and 5 clients.
skyswarm_executable(bench_view SOURCES bench_view.cpp DEPS swarm_world_node swarm_dds swarm_common nlohmann_json::nlohmann_json)
target_compile_definitions(bench_view PRIVATE ASIO_STANDALONE)
add_dependencies(bench_view swarm-view skyswarm_share)
