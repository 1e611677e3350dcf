# Three vehicles in open space: the launcher's process tests fly given reference trajectories. One wall stands
# beside the corridor, never in the way, for the agents to map.
name: open-3
seed: 5
world:
  bounds: {min: [-3, -6, 0], max: [15, 6, 4]}
  obstacles:
    - {type: box, center: [6, 5.2, 1.5], size: [4, 0.4, 3]}   # 2 m beside vehicle 3's line
agents:
  - {id: 1, priority: 1, start: [0, -3, 1.0], goal: [12, -1, 1.0]}
  - {id: 2, priority: 2, start: [0, 0, 1.5], goal: [12, 0, 2.0]}
  - {id: 3, priority: 3, start: [0, 3, 1.0], goal: [12, 1, 1.0]}
mission: {timeout_s: 60, goal_tolerance_m: 0.3}
