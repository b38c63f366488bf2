# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The force sweep's step halved (docs/physics.md, "How the results change with the step"): the
# paper robot at 2 N and 5 N with a 1.25 ms step, against the sweep's 2.5 ms and 5 ms.
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_force_fine_step.yaml --keep-passed --out out/physics_force_fine_step
name: physics_door_force_fine_step
mission: ../door_pass.yaml
backend: physics
physics: { step_s: 0.00125 }
time_limit_s: 150
pass:
  sim_passed: true
vary:
  - field: robot.physics.servo_stiffness_n_m_per_rad
    values: [200.0]
  - field: door.spring.closing_force_n
    values: [2.0, 5.0]
