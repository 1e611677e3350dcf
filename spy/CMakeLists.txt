# spy/: swarm-spy, the swarm's inspection tool. Its logic is a DDS-free library (participants and endpoints
# as plain records, rates, sample formatting; the IDL -> JSON conversions), tested without a live swarm; the
# DDS side (discovery listener, readers) is a second library; spy_args parses the command line, spy_verbs
# carries out each verb, and main calls the two.
skyswarm_library(swarm_spy_model
  SOURCES spy_model.cpp idl_json.cpp
  DEPS swarm_idl nlohmann_json::nlohmann_json)

skyswarm_library(swarm_spy_node
  SOURCES spy_node.cpp
  DEPS swarm_spy_model swarm_dds swarm_common)

# The recorder's file side (MCAP), free of DDS. The build's commit goes into every recording (at configure time).
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE SKYSWARM_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SKYSWARM_COMMIT)
  set(SKYSWARM_COMMIT unknown)
endif()
skyswarm_library(swarm_spy_record
  SOURCES recorder.cpp
  DEPS swarm_record swarm_idl)
target_compile_definitions(swarm_spy_record PRIVATE SKYSWARM_COMMIT="${SKYSWARM_COMMIT}")

skyswarm_executable(swarm-spy SOURCES main.cpp spy_args.cpp spy_verbs.cpp
  DEPS swarm_spy_node swarm_spy_record swarm_dds CLI11::CLI11)
