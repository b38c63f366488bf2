# yaml-language-server: $schema=../../schemas/world.schema.json
# The narrowest leaf of the family (0.40 m), its knob 5 cm from the free edge, low (0.21 m).
# A door of the family docs/door_pass.md measures. Format: docs/world-file.md.
# World axes as in paper_door.yaml: the wall along the world y axis at x = 0, inside x < 0, the
# robot outside. The hinge is at the origin; the closed leaf spans y = 0 .. 0.4, opening toward the robot.
name: narrow_door
walls:
  - { name: wall_hinge_side, from_m: [0.0, -4.0], to_m: [0.0, -0.03], thickness_m: 0.04 }
  - { name: wall_latch_side, from_m: [0.0, 0.43], to_m: [0.0, 4.0], thickness_m: 0.04 }
door:
  hinge_m: [0.0, 0.0]
  closed_direction: [0.0, 1.0]
  inside_normal: [-1.0, 0.0]
  width_m: 0.4
  height_m: 0.62
  thickness_m: 0.02
  max_opening: { deg: 110 }
  knob: { distance_from_hinge_m: 0.35, height_m: 0.21, standoff_m: 0.04 }
  spring:
    closing_force_n: 2.0
    stiffness_n_m_per_rad: 0.2
    damping_n_m_s_per_rad: 1.0
    inertia_kg_m2: 0.08          # a 1.5 kg leaf: m w² / 3
  hook: { capture_distance_m: 0.03, max_angular_speed_rad_s: 1.5 }
