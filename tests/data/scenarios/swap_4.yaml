# Four vehicles at the corners of a square swap diagonally, so that all four lines meet in the middle,
# around a few trees: the priority rules, the reciprocal term and braking all take part. The determinism
# test flies it several times and requires byte-identical ground truth.
name: swap-4
seed: 11
world:
  bounds: {min: [-10, -10, 0], max: [10, 10, 4]}
  obstacles:
    - {type: cylinder, center: [2.5, -1.0, 2], radius: 0.4, height: 4}
    - {type: cylinder, center: [-2.0, 2.0, 2], radius: 0.4, height: 4}
    - {type: box, center: [0.0, 5.5, 2], size: [1.0, 1.0, 4]}
agents:
  - {id: 1, priority: 1, start: [-7, -7, 1.2], goal: [7, 7, 1.2]}
  - {id: 2, priority: 2, start: [7, 7, 1.2], goal: [-7, -7, 1.2]}
  - {id: 3, priority: 3, start: [7, -7, 1.2], goal: [-7, 7, 1.2]}
  - {id: 4, priority: 4, start: [-7, 7, 1.2], goal: [7, -7, 1.2]}
mission: {timeout_s: 60, goal_tolerance_m: 0.5}
