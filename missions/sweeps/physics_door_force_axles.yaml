# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The force sweep of physics_door_force.yaml on impulse wheel axles (four Gauss–Seidel
# iterations per substep) and 40 g hubs with 170 g links (the same 6.3 kg at ×1): how much the
# answer to the paper's open question depends on where the wheels' mass sits and on how the
# axles are solved (docs/physics.md, "The paper's open question"). The same grid and step:
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_force_axles.yaml --jobs 2 \
#       --keep-passed --out out/physics_force_axles
#   python3 scripts/physics-force-table.py out/physics_force --compare out/physics_force_axles
name: physics_door_force_axles
mission: ../door_pass.yaml
backend: physics
# Half the default step: at 5 ms the pull opens the paper door 8.7° less than at 2.5 ms
# (docs/physics.md, "Speed"); the cases cost 1.7 times as much.
physics: { step_s: 0.0025, wheel_axles: impulse, pgs_iterations: 4 }
design: product
time_limit_s: 150
pass:
  sim_passed: true
# The grid runs the last variable fastest: the paper robot's mass and torque come first, so
# `--samples 4` is the force alone, `--samples 8` adds the half torque.
vary:
  - field: robot.physics.servo_stiffness_n_m_per_rad
    values: [200.0]
  # Every link's and wheel's mass, times this (the paper robot: 6.3 kg).
  - name: mass_factor
    values: [1.0, 0.5, 2.0]
  # The servos' stall torque, times this (10.6 N·m, the XM540-W270-R at 12 V).
  - name: torque_factor
    values: [1.0, 0.5]
  # The door's closing force at the knob (N); its stiffness stays the file's.
  - field: door.spring.closing_force_n
    values: [2.0, 5.0, 10.0, 20.0]
derive:
  - field: robot.physics.link_mass_kg
    expr: "0.17 * mass_factor"
  - field: robot.physics.wheel_mass_kg
    expr: "0.04 * mass_factor"
  - field: robot.physics.servo_stall_torque_n_m
    expr: "nominal * torque_factor"
