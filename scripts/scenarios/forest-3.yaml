# The default mission: three vehicles cross a random forest like the paper's section 5.3 (44 x 24 m,
# 1 m grid, 40 trees), with crossing start/goal pairs so their paths interact.
name: forest-3
seed: 42
world:
  bounds: {min: [-2, -12, 0], max: [42, 12, 5]}
  forest: {count: 40, min: [5, -10], max: [35, 10], radius: [0.3, 0.7], height: [3, 5]}
agents:
  - {id: 1, priority: 1, start: [0, -6, 1.0], goal: [40, 6, 1.0]}
  - {id: 2, priority: 2, start: [0, 0, 1.0], goal: [40, 0, 1.0]}
  - {id: 3, priority: 3, start: [0, 6, 1.0], goal: [40, -6, 1.0]}
mission: {timeout_s: 120, goal_tolerance_m: 0.5}
