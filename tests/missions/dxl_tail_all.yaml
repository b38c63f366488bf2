# A short phase 2 over every admissible mode, for the Dynamixel backend's real-time test
# (tests/dynamixel/realtime.rs): the robot, world, start posture and gains of
# missions/tail_transport.yaml, with `modes: all` (894 phase-2 modes) instead of s2 and a short
# tail move, so that a run on the emulator in real time stays short while selections over every
# mode keep running beside the control cycles.
name: dxl_tail_all
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
params:
  k_p: [0.5]
phases:
  - name: settle
    controller: hold
    transitions:
      - { timeout_s: 0.3, next: move_tail }
  - name: move_tail
    controller: two_point
    modes: all
    targets:
      head: { hold: true }
      tail:
        frame: world
        law: min_jerk
        waypoints:
          - { t_s: 4.0, pose: [-1.45, -1.15, 1.5] }
    transitions:
      - { timeout_s: 4.0, next: done }
expect: { outcome: passed, max_duration_s: 10 }
