# Three vehicles on parallel straight lines past a box: the world's process-level tests fly it with the
# scripted agent fixture (tests/simulator/scripted_agent.cpp).
name: scripted-3
seed: 11
world:
  bounds: {min: [-2, -6, 0], max: [16, 6, 4]}
  obstacles:
    - {type: box, center: [7, 3.5, 1.5], size: [2, 1, 3]}   # 1.5 m beside vehicle 3's line
agents:
  - {id: 1, priority: 1, start: [0, -2, 1.0], goal: [12, -2, 1.0]}
  - {id: 2, priority: 2, start: [0, 0, 1.5], goal: [12, 0, 1.5]}
  - {id: 3, priority: 3, start: [0, 2, 1.0], goal: [12, 2, 1.0]}
mission: {timeout_s: 40, goal_tolerance_m: 0.3}
