# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The force sweep with its step halved (docs/physics.md, "How much the solver settings
# matter"): the grid of physics_door_force.yaml, case for case, at 1.25 ms instead of 2.5 ms.
# `--samples 4` is the paper robot alone.
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_force_fine_step.yaml --keep-passed --out out/physics_force_fine_step
name: physics_door_force_fine_step
mission: ../door_pass.yaml
backend: physics
physics: { step_s: 0.00125 }
design: product
time_limit_s: 150
pass:
  sim_passed: true
vary:
  - field: robot.physics.servo_stiffness_n_m_per_rad
    values: [200.0]
  - name: mass_factor
    values: [1.0, 0.5, 2.0]
  - name: torque_factor
    values: [1.0, 0.5]
  - field: door.spring.closing_force_n
    values: [2.0, 5.0, 10.0, 20.0]
derive:
  - field: robot.physics.link_mass_kg
    expr: "nominal * mass_factor"
  - field: robot.physics.wheel_mass_kg
    expr: "nominal * mass_factor"
  - field: robot.physics.servo_stall_torque_n_m
    expr: "nominal * torque_factor"
