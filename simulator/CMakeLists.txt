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

skyswarm_library(swarm_world_node
  SOURCES node/world_node.cpp node/world_description.cpp
  DEPS swarm_sim swarm_dds spdlog::spdlog)

skyswarm_executable(swarm-world SOURCES main.cpp DEPS swarm_world_node swarm_common CLI11::CLI11)
