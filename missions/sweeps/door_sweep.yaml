# Where the door-passing mission breaks: each case changes one thing of the paper's door or of
# the start posture, the rest as in the files (the table "Where it breaks" in docs/door_pass.md
# is this sweep's results.csv). Format: docs/sweeps.md.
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
  # Door width (m); the knob stays 0.42 m from the hinge.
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
  # Start posture along the wall (door frame x, m): + toward the latch side, − toward the hinge.
  - name: start_along_m
    values: [0.02, 0.04, 0.06, 0.08, -0.02, -0.04, -0.06]
    nominal: 0.0
  # Start posture toward the wall (door frame y, m): + closer, − farther away.
  - name: start_toward_wall_m
    values: [0.02, 0.04, -0.02, -0.04, -0.08]
    nominal: 0.0
  # Start posture turned (degrees, counter-clockwise seen from above).
  - name: start_turn_deg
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
  - field: "start.base_xy_m[0]"
    expr: "nominal + start_along_m"
  - field: "start.base_xy_m[1]"
    expr: "nominal + start_toward_wall_m"
  - field: start.base_yaw
    expr: "nominal + start_turn_deg * PI() / 180.0"
