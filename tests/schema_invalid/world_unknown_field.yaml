# yaml-language-server: $schema=../../schemas/world.schema.json
# Malformed: `colour` is not a world field.
# The self-closing door of the paper (Fig. 1, Sec. 6). Format: docs/world-file.md.
# World axes: z up, ground z = 0. The wall runs along the world y axis at x = 0; inside is
# x < 0, the robot starts outside (x > 0). The hinge is at the origin; the closed leaf spans
# y = 0 .. 0.47 and opens toward the robot (a pulling door).
name: paper_door
walls:
  # Wall centre lines at x = 0; they end 1 cm short of the leaf (the jambs are these ends).
  # Long enough that the robot cannot go around the door.
  - { name: wall_hinge_side, from_m: [0.0, -4.0], to_m: [0.0, -0.03], thickness_m: 0.04 }
  - { name: wall_latch_side, from_m: [0.0, 0.50], to_m: [0.0, 4.0], thickness_m: 0.04 }
door:
  hinge_m: [0.0, 0.0]
  closed_direction: [0.0, 1.0]     # from the hinge to the free edge of the closed leaf
  inside_normal: [-1.0, 0.0]       # inside is x < 0
  width_m: 0.47                    # Sec. 6
  height_m: 0.62                   # Sec. 6
  thickness_m: 0.02
  max_opening: { deg: 110 }
  knob:
    distance_from_hinge_m: 0.42    # near the free edge
    height_m: 0.25                 # Sec. 6
    standoff_m: 0.04               # from the leaf's outside face
  spring:
    closing_force_n: 2.0           # Sec. 6: "the force required to open the door is approximately 2.0 N"
    stiffness_n_m_per_rad: 0.2
    damping_n_m_s_per_rad: 1.0
    inertia_kg_m2: 0.11            # a 1.5 kg leaf of 0.47 m: m w² / 3
  hook:
    capture_distance_m: 0.03
    max_angular_speed_rad_s: 1.5
# Where the robot really stands relative to where a mission assumes it (the truth only; the
# estimate starts from the assumed start). Zero here; sweeps vary it (missions/sweeps/).
placement_error: { xy_m: [0.0, 0.0], yaw: 0.0 }
robot_start:
  # Straight, outside, parallel to the wall, head toward +y (the hook side of the doorway).
  base_xy_m: [0.6, -0.9]
  base_yaw: { deg: 90 }
colour: red
