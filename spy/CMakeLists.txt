# spy/: swarm-spy, the swarm's inspection tool. Its logic is a DDS-free library (participants and endpoints
# as plain records, rates, sample formatting; the IDL -> JSON conversions), tested without a live swarm; the
# DDS side (discovery listener, readers) is a second library; main only parses the verbs.
skyswarm_library(swarm_spy_model
  SOURCES spy_model.cpp idl_json.cpp
  DEPS swarm_idl nlohmann_json::nlohmann_json)

skyswarm_library(swarm_spy_node
  SOURCES spy_node.cpp
  DEPS swarm_spy_model swarm_dds swarm_common)

skyswarm_executable(swarm-spy SOURCES main.cpp DEPS swarm_spy_node swarm_dds CLI11::CLI11)
