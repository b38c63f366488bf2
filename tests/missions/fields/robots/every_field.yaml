# yaml-language-server: $schema=../../../../schemas/robot.schema.json
# Every field of the robot format at least once (the paper robot's geometry, explicit ids,
# zero offsets in each angle form, directions). See ../every_field.yaml.
name: every_field_robot
wheel_pairs: 15
head_wheels: 2
link_length_m: 0.0985
wheel_radius_m: 0.04
joint_limits:
  yaw: { deg: 100 }
  pitch: { rad: 2.0943951 }
max_adjacent_lifted: 2
hook_offset_m: [0.03, 0.0, -0.02]
body_radius_m: 0.045
lift_height_m: 0.005
joint_speed_limits: { yaw_rad_s: 2.0, pitch_rad_s: 1.5 }
servos:
  model: XM540-W270-R
  ids: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29]
  zero_offsets: [{ deg: 1 }, { rad: -0.01 }, 0.02, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  directions: [1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1]
  baud: 1000000
physics:
  link_mass_kg: 0.2
  wheel_mass_kg: 0.01
  wheel_width_m: 0.015
  wheel_track_m: 0.1
  wheel_friction: 1.0
  body_friction: 0.3
  hook_pull_off_n: 15.0
  servo_stall_torque_n_m: 10.6
  servo_stiffness_n_m_per_rad: 60.0
mode_sets:
  # Table 3 of the paper.
  s1:
    phase: 1
    modes:
      - LLGGGLGGLLGGLLG
      - LLGGGLGLGLGLGLG
      - LLGGGLLGGLLGGLG
      - LLGGLGGLLGGLLGG
      - LLGGLGLGLGLGLGG
  s2:
    phase: 2
    modes:
      - LLGLLGGLGLGLGLL
      - LLGGLGLGLLGLLGL
      - LLGLLGGLGLGLLGL
      - LLGLLGLLGGLGLGL
      - LLGLLGLLGLGGLGL
