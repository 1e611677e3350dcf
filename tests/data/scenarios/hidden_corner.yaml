# Unknown space must not become a hazard: the vehicle flies east at v_max along the south face of a long
# wall and turns north around its east end towards the goal. Right behind the corner, on the way, stands a
# pillar the wall hides from every point of the approach; the lidar sees it only once the vehicle is about
# at the corner. A trajectory committed into the unseen space behind the corner would have no room left to
# stop; the back end's rule (rest before space not seen free, and never commit to a trajectory whose brake
# would end there) slows the vehicle into the corner instead.
name: hidden-corner
seed: 21
world:
  bounds: {min: [-4, -4, 0], max: [16, 9, 4]}
  obstacles:
    - {type: box, center: [3.5, 1.15, 2], size: [13, 0.5, 4]}        # x from -3 to 10, y from 0.9 to 1.4
    - {type: cylinder, center: [11.3, 2.4, 2], radius: 0.4, height: 4}  # hidden behind the corner
agents:
  - {id: 1, priority: 1, start: [-1, 0, 1.0], goal: [11.5, 6.5, 1.0]}
mission: {timeout_s: 60, goal_tolerance_m: 0.5}
planner: {v_max: 3.0}          # fast: braking takes 1.5 m, and 1.5 replan periods cover 3.75 m
