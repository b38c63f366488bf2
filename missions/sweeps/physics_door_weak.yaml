# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Does the door drag the robot in the enter, or does the robot slide by itself? The door mission
# set up for the physics backend (missions/door_pass_physics.yaml) on doors weaker than the
# paper's 2 N (docs/physics.md, "door_pass on the physics backend"). The default 5 ms step; one
# case at a time:
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_weak.yaml --jobs 1 \
#       --keep-passed --out out/physics_door_weak
#   python3 scripts/physics-door-run.py --table out/physics_door_weak/runs/*
name: physics_door_weak
mission: ../door_pass_physics.yaml
backend: physics
time_limit_s: 150
pass:
  sim_passed: true
vary:
  # The door's closing force at the knob (N); its stiffness stays the file's.
  - field: door.spring.closing_force_n
    values: [0.5, 1.0]
