# agent/: swarm-agent. Algorithms are plain libraries; only agent/node/ touches DDS.
# The agent's side of control: the latency predictor (the controller itself is common/control, shared with the
# world).
skyswarm_library(swarm_agent_control
  SOURCES control/latency_predictor.cpp
  DEPS swarm_control swarm_common Eigen3::Eigen)


skyswarm_library(swarm_mission
  SOURCES mission/mission_fsm.cpp
  DEPS swarm_control swarm_common)

# Perception (paper section 3.1): PCL filter, rolling buffer, distance field, OctoMap, 2-D grid.
find_package(PCL 1.13 REQUIRED COMPONENTS common filters)
find_package(octomap REQUIRED)
find_package(PNG REQUIRED)
skyswarm_library(swarm_mapping
  SOURCES mapping/scan_filter.cpp mapping/voxel_map.cpp mapping/distance_field.cpp mapping/grid2d.cpp
          mapping/persistent_map.cpp mapping/perception.cpp
  DEPS swarm_common Eigen3::Eigen ${PCL_LIBRARIES} ${OCTOMAP_LIBRARIES} PNG::PNG)
target_include_directories(swarm_mapping SYSTEM PUBLIC ${PCL_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
target_compile_definitions(swarm_mapping PUBLIC ${PCL_DEFINITIONS})

# The agent's tick without DDS: perception, planning, state machine, controller.
skyswarm_library(swarm_agent_core
  SOURCES core/agent_core.cpp
  DEPS swarm_planning swarm_mission swarm_mapping swarm_agent_control swarm_control swarm_common spdlog::spdlog)

# The agent's side of the wire without DDS: the samples it receives, checked and assembled into ticks
# (tick_barrier), and the samples it sends (own_samples). AgentLink, the replay and in-process missions use them.
skyswarm_library(swarm_agent_samples
  SOURCES node/peer_samples.cpp node/sample_checks.cpp node/tick_barrier.cpp node/own_samples.cpp
  DEPS swarm_agent_core swarm_idl swarm_common spdlog::spdlog)

# The DDS boundary of the agent process (link_watch is its DDS-free reconnect rule).
skyswarm_library(swarm_agent_node
  SOURCES node/agent_link.cpp node/link_watch.cpp
  DEPS swarm_agent_samples swarm_agent_core swarm_dds swarm_common spdlog::spdlog)

skyswarm_executable(swarm-agent SOURCES main.cpp
  DEPS swarm_agent_replay swarm_agent_node swarm_agent_core swarm_common CLI11::CLI11)


# Front end (paper section 4.1): RRT* on the 2-D grid and the priority rules.
skyswarm_library(swarm_front_end
  SOURCES front_end/path_geometry.cpp front_end/rrt_star.cpp front_end/priority_planner.cpp
  DEPS swarm_mapping swarm_common Eigen3::Eigen)

# Back end (paper section 4.2): min-snap polynomial, B-spline optimisation with NLopt, receding horizon.
find_package(NLopt CONFIG REQUIRED PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
skyswarm_library(swarm_back_end
  SOURCES back_end/min_snap.cpp back_end/bspline_optimizer.cpp back_end/receding_horizon.cpp
  DEPS swarm_common Eigen3::Eigen NLopt::nlopt_cxx)

# The agent's planning pipeline: front end and back end between the maps and the controller.
skyswarm_library(swarm_planning
  SOURCES planning/agent_planner.cpp
  DEPS swarm_front_end swarm_back_end swarm_mapping swarm_common)

# One agent re-run offline from a recording (swarm-agent --replay): no world, no DDS participant.
skyswarm_library(swarm_agent_replay
  SOURCES replay/replay.cpp replay/tick_dump.cpp
  DEPS swarm_agent_samples swarm_agent_core swarm_record swarm_spy_model swarm_dds swarm_common
       nlohmann_json::nlohmann_json)
