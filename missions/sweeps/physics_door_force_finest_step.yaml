# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The paper robot against a 5 N door with the force sweep's step quartered (docs/physics.md,
# "How much the solver settings matter"): case 1 of physics_door_force.yaml at 0.625 ms, where
# the pull's door angle still moves by 6° from 2.5 ms to 1.25 ms.
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_force_finest_step.yaml --keep-passed --out out/physics_force_finest_step
name: physics_door_force_finest_step
mission: ../door_pass.yaml
backend: physics
physics: { step_s: 0.000625 }
time_limit_s: 150
pass:
  sim_passed: true
vary:
  - field: robot.physics.servo_stiffness_n_m_per_rad
    values: [200.0]
  - field: door.spring.closing_force_n
    values: [5.0]
