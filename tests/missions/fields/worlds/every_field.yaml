# yaml-language-server: $schema=../../../../schemas/world.schema.json
# Every field of the world format at least once (the paper's door). See ../every_field.yaml.
name: every_field_world
walls:
  - { name: wall_hinge_side, from_m: [0.0, -4.0], to_m: [0.0, -0.03], thickness_m: 0.04 }
  - { name: wall_latch_side, from_m: [0.0, 0.50], to_m: [0.0, 4.0], thickness_m: 0.04 }
door:
  hinge_m: [0.0, 0.0]
  closed_direction: [0.0, 1.0]
  inside_normal: [-1.0, 0.0]
  width_m: 0.47
  height_m: 0.62
  thickness_m: 0.02
  max_opening: { deg: 110 }
  initial_opening: { rad: 0.1 }
  knob:
    distance_from_hinge_m: 0.42
    height_m: 0.25
    standoff_m: 0.04
  spring:
    closing_force_n: 2.0
    stiffness_n_m_per_rad: 0.2
    damping_n_m_s_per_rad: 1.0
    inertia_kg_m2: 0.11
  hook:
    capture_distance_m: 0.03
    max_angular_speed_rad_s: 1.5
robot_start:
  base_xy_m: [0.6, -0.9]
  base_yaw: { deg: 90 }
  joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
placement_error: { xy_m: [0.01, -0.02], yaw: { deg: 1 } }
