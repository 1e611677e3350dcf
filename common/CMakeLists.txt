# common: no algorithms. Configuration and scenario loading, seeded randomness, logging, and the RAII DDS
# layer over the generated IDL types.
skyswarm_library(swarm_common
  SOURCES
    config/params.cpp
    scenario/scenario.cpp
    scenario/reference_file.cpp
    log/log.cpp
    core/process.cpp
    core/paths.cpp
    math/bspline.cpp
  DEPS Eigen3::Eigen yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json)

# The cascaded controller: the agent's, and the world's for setpoint commands (the controller next to the
# vehicle).
skyswarm_library(swarm_control
  SOURCES control/controller.cpp
  DEPS swarm_common Eigen3::Eigen)

skyswarm_library(swarm_dds
  SOURCES
    dds/options.cpp
    dds/participant.cpp
    dds/shm_ports.cpp
    dds/network.cpp
    dds/resource_limits.cpp
    dds/agent_filter.cpp
    dds/security.cpp
  DEPS swarm_common swarm_idl fastrtps fastcdr CLI11::CLI11 OpenSSL::Crypto)

# MCAP files (recording, playback, replay): the file format only, no DDS.
skyswarm_library(swarm_record
  SOURCES record/mcap.cpp
  DEPS zstd::libzstd_shared)
