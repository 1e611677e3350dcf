# The paper's Fig. 8: two vehicles on one line fly towards each other's start at full speed (1.5 m/s), an
# exactly symmetric head-on in open space. Neither the front end's lines nor the reciprocal term's gradient
# (which lies along the line) break the symmetry by themselves: the priority rules see the collinear paths
# as a conflict and the lower-priority vehicle takes a parallel path at least crossing_clearance away.
name: head-on-2
seed: 8
world:
  bounds: {min: [-3, -6, 0], max: [23, 6, 4]}
agents:
  - {id: 1, priority: 1, start: [0, 0, 1.2], goal: [20, 0, 1.2]}
  - {id: 2, priority: 2, start: [20, 0, 1.2], goal: [0, 0, 1.2]}
mission: {timeout_s: 60, goal_tolerance_m: 0.5}
