# simulator/: swarm-world. Plain libraries (physics, sensors, sim, report) plus the DDS node.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

skyswarm_library(swarm_sim
  SOURCES
    physics/physics_world.cpp
    sensors/lidar.cpp
    sim/world_sim.cpp
    report/mission_recorder.cpp report/shortest_path.cpp report/ground_truth_log.cpp
  DEPS swarm_common swarm_control PkgConfig::ODE Eigen3::Eigen nlohmann_json::nlohmann_json)
# ODE's public header uses dSINGLE/dDOUBLE from its pkg-config flags; Debian builds double precision.

# The world's mission logic without DDS (core/): the slots of the agents, the end rules, the samples a tick
# shares, and the mission's files.
skyswarm_library(swarm_world_core
  SOURCES core/world_core.cpp core/world_samples.cpp core/mission_files.cpp
  DEPS swarm_sim swarm_idl spdlog::spdlog nlohmann_json::nlohmann_json)

skyswarm_library(swarm_world_node
  SOURCES node/world_node.cpp node/world_description.cpp
  DEPS swarm_world_core swarm_sim swarm_dds spdlog::spdlog)

skyswarm_executable(swarm-world SOURCES main.cpp DEPS swarm_world_node swarm_common CLI11::CLI11)
