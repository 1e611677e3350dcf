# agent/: swarm-agent. Algorithms are plain libraries; only agent/node/ touches DDS.
skyswarm_library(swarm_control
  SOURCES control/controller.cpp
  DEPS swarm_common Eigen3::Eigen)

# The DDS boundary of the agent process.
skyswarm_library(swarm_agent_node
  SOURCES node/agent_link.cpp
  DEPS swarm_dds swarm_common spdlog::spdlog)
