# yaml-language-server: $schema=../schemas/mission.schema.json
# Valve turning: the head traces a horizontal circle at a raised height, the body below it
# moving through the wheel constraints (phase-1 model, Table 3's mode set s1).
name: head_circle
robot: robots/paper_snake15.yaml
world: worlds/open_floor.yaml
params:
  k_p: [0.5]
phases:
  - name: settle
    controller: hold
    transitions:
      - { timeout_s: 0.5, next: circle }
  - name: circle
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
          to: { deg: 360 }
          along_axis_m: 0.2626
          orientation: [0.0, -0.1, 0.0]
          turn: false
          duration_s: 20.0
          law: min_jerk
    transitions:
      - { when: "state.limited && state.phase_t > 5.0", next: abort, reason: "input limit tripped" }
      - { timeout_s: 21.0, next: done }
expect: { outcome: passed, max_duration_s: 30 }
