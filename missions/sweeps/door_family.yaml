# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The door family the door-passing mission should pass: doors of the paper's kind drawn
# uniformly and independently (docs/door_pass.md). Format: docs/sweeps.md.
#
#   cargo run --release -- sweep run missions/sweeps/door_family.yaml --out out/door_family
#   cargo run --release -- sweep report out/door_family
name: door_family
mission: ../door_pass.yaml
backend: kinematic
samples: 200
seed: 1
pass:
  sim_passed: true
  max_collisions: 0
  joints_below_limit: true
  v2_v3_positive: true
vary:
  - field: door.width_m
    uniform: [0.40, 0.65]
  - field: door.thickness_m
    uniform: [0.01, 0.03]
  # The knob's distance from the free edge (m); from the hinge it is the width less this.
  - name: knob_from_free_edge_m
    uniform: [0.03, 0.08]
  - field: door.knob.height_m
    uniform: [0.20, 0.30]
  - field: door.knob.standoff_m
    uniform: [0.03, 0.05]
  - field: door.spring.closing_force_n
    uniform: [1.0, 4.0]
  # The hinge on either side: 1 is the mirror image of the paper's door (hinge at the far end
  # of the doorway, the leaf closing toward −y).
  - name: mirrored
    choice: [0, 1]
  # The robot placed by hand: the truth starts this far from the mission's assumed start,
  # unknown to the estimate.
  - field: "placement_error.xy_m[0]"
    uniform: [-0.03, 0.03]
  - field: "placement_error.xy_m[1]"
    uniform: [-0.03, 0.03]
  - field: placement_error.yaw
    uniform: [-0.05236, 0.05236]
  # Stiffness and damping of the hinge, times the paper door's.
  - name: stiffness_factor
    uniform: [0.5, 2.0]
  - name: damping_factor
    uniform: [0.5, 2.0]
derive:
  - field: door.knob.distance_from_hinge_m
    expr: "door_width_m - knob_from_free_edge_m"
  - field: door.spring.stiffness_n_m_per_rad
    expr: "nominal * stiffness_factor"
  - field: door.spring.damping_n_m_s_per_rad
    expr: "nominal * damping_factor"
  # A 1.5 kg leaf: m w² / 3.
  - field: door.spring.inertia_kg_m2
    expr: "1.5 * door_width_m * door_width_m / 3.0"
  # The doorway: the wall ends 3 cm from the closed leaf on either side. As the paper's, the
  # hinge is at y = 0 and the leaf spans +y; mirrored, the hinge is at y = w + 0.03 and the leaf
  # spans −y down to 0.03.
  - field: "door.hinge_m[1]"
    expr: "if mirrored == 1 { door_width_m + 0.03 } else { 0.0 }"
  - field: "door.closed_direction[1]"
    expr: "if mirrored == 1 { -1.0 } else { 1.0 }"
  - field: "walls[wall_hinge_side].from_m[1]"
    expr: "if mirrored == 1 { door_width_m + 0.06 } else { -4.0 }"
  - field: "walls[wall_hinge_side].to_m[1]"
    expr: "if mirrored == 1 { 4.0 } else { -0.03 }"
  - field: "walls[wall_latch_side].from_m[1]"
    expr: "if mirrored == 1 { -4.0 } else { door_width_m + 0.03 }"
  - field: "walls[wall_latch_side].to_m[1]"
    expr: "if mirrored == 1 { 0.0 } else { 4.0 }"
