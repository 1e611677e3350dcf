# launch/: swarm-launch, the whole mission on this host (a world and one agent per vehicle, each its own process).
skyswarm_executable(swarm-launch SOURCES main.cpp launch_options.cpp mission_launch.cpp
  DEPS swarm_dds swarm_common CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(swarm-launch swarm-world swarm-agent)
