# Eight vehicles evenly spaced on a circle of radius 8 m each fly to the point opposite (an antipodal swap):
# all eight lines meet in the centre at the same time. The priority rules can not uncross eight diameters, so
# most vehicles end by yielding; the reciprocal term, the separation check and the staggered replans keep
# every pair at least d_uav apart.
name: circle-8
seed: 88
world:
  bounds: {min: [-11, -11, 0], max: [11, 11, 4]}
agents:
  - {id: 1, priority: 1, start: [8, 0, 1.2], goal: [-8, 0, 1.2]}
  - {id: 2, priority: 2, start: [5.657, 5.657, 1.2], goal: [-5.657, -5.657, 1.2]}
  - {id: 3, priority: 3, start: [0, 8, 1.2], goal: [0, -8, 1.2]}
  - {id: 4, priority: 4, start: [-5.657, 5.657, 1.2], goal: [5.657, -5.657, 1.2]}
  - {id: 5, priority: 5, start: [-8, 0, 1.2], goal: [8, 0, 1.2]}
  - {id: 6, priority: 6, start: [-5.657, -5.657, 1.2], goal: [5.657, 5.657, 1.2]}
  - {id: 7, priority: 7, start: [0, -8, 1.2], goal: [0, 8, 1.2]}
  - {id: 8, priority: 8, start: [5.657, -5.657, 1.2], goal: [-5.657, 5.657, 1.2]}
mission: {timeout_s: 90, goal_tolerance_m: 0.5}
