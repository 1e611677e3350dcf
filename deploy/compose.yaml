# skyswarm: the 'forest-3' mission in containers, one world and 3 agents, in lockstep. Made by
# `scripts/swarm compose forest-3 FILE` (deploy/make-compose). Once the base image exists (deploy/make-base-image, or
# SKYSWARM_BASE=a registry's Debian 12 image), from the repository root:
#   docker-compose -f FILE up --build --exit-code-from world
# The world exits when the mission ends (0 success, 1 failed); the agents leave on its end-of-mission clock.
# Output in ../out/forest-3/ (relative to this file): report.json, ground_truth.csv, world.json, the agents' maps.

x-skyswarm: &skyswarm
  image: skyswarm
  build:
    context: ..
    dockerfile: deploy/Dockerfile
    args:
      BASE: ${SKYSWARM_BASE:-debian:bookworm}  # or a registry's Debian 12 image
  networks: [swarm]
  environment:
    SWARM_DOMAIN: "0"
    SWARM_QOS_PROFILE: network
    SWARM_INTERFACE: eth0
  volumes:
    - ../out/forest-3:/out

services:
  world:
    <<: *skyswarm
    hostname: world
    command: [swarm-world, --scenario, forest-3, --out, /out, --serve-discovery, "11811"]
  agent-1:
    <<: *skyswarm
    hostname: agent-1
    depends_on: [world]
    command: [swarm-agent, --scenario, forest-3, --id, "1", --out, /out, --discovery-server, "world:11811"]
  agent-2:
    <<: *skyswarm
    hostname: agent-2
    depends_on: [world]
    command: [swarm-agent, --scenario, forest-3, --id, "2", --out, /out, --discovery-server, "world:11811"]
  agent-3:
    <<: *skyswarm
    hostname: agent-3
    depends_on: [world]
    command: [swarm-agent, --scenario, forest-3, --id, "3", --out, /out, --discovery-server, "world:11811"]

networks:
  swarm:
    internal: true  # no route off the host: DDS traffic stays between these containers
