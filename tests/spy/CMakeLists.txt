skyswarm_test(test_spy_model SOURCES test_spy_model.cpp DEPS swarm_spy_model LABELS unit)
skyswarm_test(test_spy_process SOURCES test_spy_process.cpp DEPS swarm_common Eigen3::Eigen nlohmann_json::nlohmann_json LABELS process
  REALTIME "Spy.InspectsALiveMission*")
add_dependencies(test_spy_process swarm-spy swarm-world swarm-agent)
