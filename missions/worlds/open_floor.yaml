# yaml-language-server: $schema=../../schemas/world.schema.json
# An open floor without walls, for missions that are not about the door. The robot starts with
# its head raised (hook at about 0.24 m) and its base in a gentle wave, so that the models of
# phase 1 and 2 are well away from their singular configurations.
name: open_floor
walls: []
robot_start:
  base_xy_m: [0.0, 0.0]
  base_yaw: 0.0
  joints: [0, -0.3, 0, -0.3, 0, 0.7, 0.0, 0.0, 0.4304, 0.0, 0.5997, 0.0, 0.4053, 0.0, -0.035, 0.0, -0.4541, 0.0, -0.5977, 0.0, -0.3788, 0.0, 0.0699, 0.0, 0.4762, 0.0, 0.5936, 0.0, 0.351]
