# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The physics door mission (missions/door_pass_physics.yaml) with impulse wheel axles: each
# wheel its own body on an impulse joint, four Gauss–Seidel iterations per substep, on the
# robot with 40 g hubs and 170 g links (the same 6.3 kg) — about three times faster than the
# multibody axles, and not the same plant (docs/physics.md, "Speed"). One case; for the
# multibody axles on the same robot, run it with the `physics:` line below removed.
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_axles.yaml --keep-passed \
#       --out out/physics_axles
#   python3 scripts/physics-door-run.py out/physics_axles/runs/*
name: physics_door_axles
mission: ../door_pass_physics.yaml
backend: physics
physics: { wheel_axles: impulse, pgs_iterations: 4 }
time_limit_s: 150
pass:
  sim_passed: true
vary:
  - field: robot.physics.link_mass_kg
    values: [0.17]
  - field: robot.physics.wheel_mass_kg
    values: [0.04]
