# agent/: swarm-agent. Algorithms are plain libraries; only agent/node/ touches DDS.
skyswarm_library(swarm_control
  SOURCES control/controller.cpp
  DEPS swarm_common Eigen3::Eigen)
