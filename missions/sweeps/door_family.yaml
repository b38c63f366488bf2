# The door family the door-passing mission should pass: doors of the paper's kind drawn
# uniformly and independently (docs/door_pass.md). Format: docs/sweeps.md.
#
#   cargo run --release -- sweep run missions/sweeps/door_family.yaml --out out/door_family
#   cargo run --release -- sweep report out/door_family
#
# Not yet addressable, so not drawn here (the world file has no such fields yet):
# - the hinge on either side (a mirrored door): add `{ field: door.<hinge side field>,
#   choice: [...] }` once the world file describes the handedness;
# - the robot placed by hand, up to 3 cm in each horizontal direction and 3° in yaw off the
#   mission's assumed start, unknown to the estimate: add `uniform` variables on the world's
#   placement-error fields once they exist (`start.…` moves the assumed start too, so it is
#   not the same thing).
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
  # The latch-side wall moves with the free edge: its end stays 3 cm beyond the closed leaf.
  - field: "walls[wall_latch_side].from_m[1]"
    expr: "door_width_m + 0.03"
