# yaml-language-server: $schema=../../schemas/sweep.schema.json
# The door mission set up for the physics backend (missions/door_pass_physics.yaml: servos at
# 200 N·m/rad, the measured estimate) and the mission-level changes tried on it, one at a time
# (docs/physics.md, "door_pass on the physics backend"). Case 0 is the mission as it is; each
# other case changes one thing. The default 5 ms step; one case at a time:
#
#   cargo run --release -- sweep run missions/sweeps/physics_door_variants.yaml --jobs 1 \
#       --keep-passed --out out/physics_variants
#   python3 scripts/physics-door-run.py out/physics_variants/runs/*
name: physics_door_variants
mission: ../door_pass_physics.yaml
backend: physics
design: one_at_a_time
time_limit_s: 150
pass:
  sim_passed: true
vary:
  # The paper's estimate (the commanded input) against the measured one.
  - field: mission.estimate
    values: [measured, commanded]
  # The door library's options: the door held wider (pulled to 56° instead of 45°), and the
  # tail's way through the gap taken half again as slowly.
  - field: "mission.phases[reach].on_enter"
    values:
      - "mem.door = door_reach_enter(mem, state, #{ pull_chord_m: 0.44 })"
      - "mem.door = door_reach_enter(mem, state, #{ tail_path: [[12.0, 0.08, -0.25], [21.0, -0.22, -0.06], [33.0, -0.27, 0.25]] })"
  # Table 3's phase-2 set instead of every admissible phase-2 mode while entering.
  - field: "mission.phases[enter].modes"
    values: [s2]
  # Stiffer servos still.
  - field: robot.physics.servo_stiffness_n_m_per_rad
    values: [400.0]
  # Lifted wheels raised higher (the paper robot's file: 5 mm).
  - field: robot.lift_height_m
    values: [0.01, 0.02]
  # Not a mission change: twice the wheels' grip on the floor, to tell a body that slides
  # because friction gives way from one whose wheels roll where the model does not expect.
  - field: robot.physics.wheel_friction
    values: [2.0]
