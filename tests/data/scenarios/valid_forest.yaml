name: valid-forest
seed: 7
world:
  bounds: {min: [-2, -12, 0], max: [42, 12, 5]}
  obstacles:
    - {type: box, center: [10, 0, 2], size: [2, 2, 4]}
    - {type: cylinder, center: [15, 3, 2], radius: 0.5, height: 4}
  forest: {count: 40, min: [5, -10], max: [35, 10], radius: [0.3, 0.7], height: [3, 5]}
  physics_rate_hz: 500
  lidar: {azimuth_step_deg: 2, range_max_m: 20}
vehicle: {mass_kg: 1.4}
agents:
  - {id: 1, priority: 1, start: [0, -6, 1.0], goal: [40, 6, 1.0]}
  - {id: 2, priority: 2, start: [0, 0, 1.2], goal: [40, 0, 1.2]}
  - {id: 3, priority: 3, start: [0, 6, 1.0], goal: [40, -6, 1.0]}
mission: {timeout_s: 90, goal_tolerance_m: 0.4}
planner: {v_max: 2.0, front_end: plain, controller: {kp_xy: 5.0}}
