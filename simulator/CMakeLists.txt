# simulator/: swarm-world. Plain libraries (physics, sensors, sim, report) plus the DDS node.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

skyswarm_library(swarm_sim
  SOURCES
    physics/physics_world.cpp
    sensors/lidar.cpp
    sim/world_sim.cpp
  DEPS swarm_common swarm_control PkgConfig::ODE Eigen3::Eigen)
# ODE's public header uses dSINGLE/dDOUBLE from its pkg-config flags; Debian builds double precision.
