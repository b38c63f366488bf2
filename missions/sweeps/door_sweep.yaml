# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Where the door-passing mission breaks: each case changes one thing of the paper's door or of
# the robot's placement (unknown to the mission), the rest as in the files (the table "Where it
# breaks" in docs/door_pass.md is this sweep's results.csv). Format: docs/sweeps.md.
#
#   cargo run --release -- sweep run missions/sweeps/door_sweep.yaml --out out/door_sweep
name: door_sweep
mission: ../door_pass.yaml
backend: kinematic
design: one_at_a_time
# A pass: the mission's own `expect` (outcome passed), the simulator's truth through the door
# with the door closed, and no collision.
pass:
  sim_passed: true
  max_collisions: 0
vary:
  # Door width (m); the knob stays 0.42 m from the hinge (the mission reads both from the world).
  - name: door_width_change_m
    values: [0.03, -0.03]
    nominal: 0.0
  # Door width with the knob moved out with the free edge (m).
  - name: door_and_knob_shift_m
    values: [0.03]
    nominal: 0.0
  # Knob height (m).
  - name: knob_height_change_m
    values: [-0.01, 0.01, -0.02, 0.02, -0.03, 0.03, -0.04, 0.04]
    nominal: 0.0
  # The closing spring: force at the knob and stiffness, both times this.
  - name: spring_factor
    values: [2.0, 3.0, 5.0]
    nominal: 1.0
  # The robot placed by hand off the start the mission assumes (the truth only; the estimate
  # starts from the assumed start): along the wall (m, + toward the latch side)…
  - name: placed_along_m
    values: [0.02, 0.04, 0.06, 0.08, -0.02, -0.04, -0.06]
    nominal: 0.0
  # …toward the wall (m, + closer, − farther away)…
  - name: placed_toward_wall_m
    values: [0.02, 0.04, -0.02, -0.04, -0.08]
    nominal: 0.0
  # …and turned about its base (degrees, counter-clockwise seen from above).
  - name: placed_turn_deg
    values: [2.0, -2.0, 3.0, -3.0, 5.0, -5.0, 8.0, -8.0]
    nominal: 0.0
derive:
  - field: door.width_m
    expr: "nominal + door_width_change_m + door_and_knob_shift_m"
  - field: door.knob.distance_from_hinge_m
    expr: "nominal + door_and_knob_shift_m"
  - field: door.knob.height_m
    expr: "nominal + knob_height_change_m"
  - field: door.spring.closing_force_n
    expr: "nominal * spring_factor"
  - field: door.spring.stiffness_n_m_per_rad
    expr: "nominal * spring_factor"
  # The paper door's wall runs along world y, the outside is +x.
  - field: "placement_error.xy_m[0]"
    expr: "-placed_toward_wall_m"
  - field: "placement_error.xy_m[1]"
    expr: "placed_along_m"
  - field: placement_error.yaw
    expr: "placed_turn_deg * PI() / 180.0"
