# yaml-language-server: $schema=../../schemas/mission.schema.json
# A short head_circle for the Dynamixel backend test (tests/dynamixel/mission.rs): the same
# robot, world, start posture, gains and mode set s1 as missions/head_circle.yaml, but a quarter
# of the circle in 3 s, so that the run in real time on the emulator stays short.
name: dxl_head_arc
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
params:
  k_p: [0.5]
phases:
  - name: settle
    controller: hold
    transitions:
      - { timeout_s: 0.5, next: arc }
  - name: arc
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: world
        arc:
          center_m: [0.478, 0.0, 0.0]
          axis: [0.0, 0.0, 1.0]
          radius_m: 0.05
          from: 0.0
          to: { deg: 90 }
          along_axis_m: 0.2626
          orientation: [0.0, -0.1, 0.0]
          turn: false
          duration_s: 3.0
          law: min_jerk
    transitions:
      - { when: "state.limited && state.phase_t > 1.0", next: abort, reason: "input limit tripped" }
      - { timeout_s: 3.2, next: done }
expect: { outcome: passed, max_duration_s: 10 }
