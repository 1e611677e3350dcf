# Three vehicles fly 45 m side by side in open space (about 35 s of sim time): long enough in realtime for a
# tool to watch the mission, and for a process to be killed and noticed while it flies.
name: long-3
seed: 6
world:
  bounds: {min: [-3, -6, 0], max: [50, 6, 4]}
agents:
  - {id: 1, priority: 1, start: [0, -3, 1.0], goal: [45, -3, 1.0]}
  - {id: 2, priority: 2, start: [0, 0, 1.5], goal: [45, 0, 1.5]}
  - {id: 3, priority: 3, start: [0, 3, 1.0], goal: [45, 3, 1.0]}
mission: {timeout_s: 90, goal_tolerance_m: 0.5}
