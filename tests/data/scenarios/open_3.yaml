# Three vehicles in open space, no obstacles: the launcher's process tests fly given reference trajectories.
name: open-3
seed: 5
world:
  bounds: {min: [-3, -6, 0], max: [15, 6, 4]}
agents:
  - {id: 1, priority: 1, start: [0, -3, 1.0], goal: [12, -1, 1.0]}
  - {id: 2, priority: 2, start: [0, 0, 1.5], goal: [12, 0, 2.0]}
  - {id: 3, priority: 3, start: [0, 3, 1.0], goal: [12, 1, 1.0]}
mission: {timeout_s: 60, goal_tolerance_m: 0.3}
