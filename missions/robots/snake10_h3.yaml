# yaml-language-server: $schema=../../schemas/robot.schema.json
# A shorter test robot: 10 wheel pairs, three head-part wheels. Used by the tests to make sure
# nothing depends on the paper robot's n = 15, n_h = 2.
name: snake10_h3
wheel_pairs: 10
head_wheels: 3
link_length_m: 0.09
wheel_radius_m: 0.035
joint_limits:
  yaw: 1.6
  pitch: { rad: 2.0 }
max_adjacent_lifted: 1
# Below half a link: capsules of half a link would touch two links on even when straight.
body_radius_m: 0.04
servos:
  model: XM540-W270-R
mode_sets: {}
