# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Between the force sweep's 2 N and 5 N (docs/physics.md, "The paper's open question"): where the
# paper robot's pull stops short of the entry angle. Its mass and torque, the same servos and step.
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_force_between.yaml --keep-passed --out out/physics_force_between
name: physics_door_force_between
mission: ../door_pass.yaml
backend: physics
physics: { step_s: 0.0025 }
time_limit_s: 150
pass:
  sim_passed: true
vary:
  - field: robot.physics.servo_stiffness_n_m_per_rad
    values: [200.0]
  - field: door.spring.closing_force_n
    values: [3.0, 4.0]
