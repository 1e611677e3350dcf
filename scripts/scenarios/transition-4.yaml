# The paper's inverse point-to-point transition: four vehicles on a circle each fly to the start of the
# vehicle opposite, so all four lines meet in the middle at the same time and the vehicles must pass each
# other there (the front end's priorities, the back end's reciprocal term). A few trees around the middle.
name: transition-4
seed: 7
world:
  bounds: {min: [-10, -10, 0], max: [10, 10, 4]}
  obstacles:
    - {type: cylinder, center: [3.5, 3.5, 2], radius: 0.4, height: 4}
    - {type: cylinder, center: [-3.5, -3.5, 2], radius: 0.4, height: 4}
agents:
  - {id: 1, priority: 1, start: [-8, 0, 1.2], goal: [8, 0, 1.2]}
  - {id: 2, priority: 2, start: [8, 0, 1.2], goal: [-8, 0, 1.2]}
  - {id: 3, priority: 3, start: [0, -8, 1.2], goal: [0, 8, 1.2]}
  - {id: 4, priority: 4, start: [0, 8, 1.2], goal: [0, -8, 1.2]}
mission: {timeout_s: 90, goal_tolerance_m: 0.5}
