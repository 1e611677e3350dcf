# The results harness's C++ parts (scripts/swarm results drives them, scripts/results.py): the paper's front-end
# comparison (Fig. 7) and back-end comparison (Table 1), each writing JSON. Built with the tests.
skyswarm_executable(results_front_end SOURCES results_front_end.cpp
  DEPS swarm_front_end swarm_test_ompl swarm_common CLI11::CLI11 nlohmann_json::nlohmann_json)
skyswarm_executable(results_back_end SOURCES results_back_end.cpp
  DEPS swarm_test_in_process swarm_front_end swarm_common CLI11::CLI11 nlohmann_json::nlohmann_json)
# The harness's own test: every stage in its minute-long form, the JSON, CSV, plots and tables it writes checked.
add_test(NAME results.TinyHarnessWritesCheckedJson
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/results/test_results.py --bin ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(results.TinyHarnessWritesCheckedJson PROPERTIES LABELS "process;results" TIMEOUT 900
  RESOURCE_LOCK mission)
