# yaml-language-server: $schema={{SCHEMA}}
# {{NAME}}: the head holds still (as if holding an object against a wall) while the tail moves
# 20 cm sideways, by two-point control (phase-2 model, Table 3's mode set s2). Docs:
# docs/missions.md. The tail target is written in `tail_at_entry`, a frame fixed at the tail's
# position and yaw when the phase begins: x ahead of the tail, y to its left (m), yaw (rad).
name: {{NAME}}
robot: {{ROBOT}}
world: {{WORLD_OPEN}}
params:
  k_p: [0.5]
phases:
  - name: settle
    controller: hold
    transitions:
      - { timeout_s: 0.5, next: move_tail }
  - name: move_tail
    controller: two_point
    modes: s2
    targets:
      head: { hold: true }
      tail:
        frame: tail_at_entry
        law: min_jerk
        waypoints:
          - { t_s: 8.0, pose: [0.0, 0.2, 0.0] }
    transitions:
      - { when: "state.limited && state.phase_t > 3.0", next: abort, reason: "input limit tripped while moving the tail" }
      - { timeout_s: 9.0, next: done }
expect: { outcome: passed, max_duration_s: 15 }
