# yaml-language-server: $schema=../schemas/mission.schema.json
# Transport by two-point control: the head holds still (as if holding an object against a wall)
# while the tail is moved to a target (phase-2 model, Table 3's mode set s2).
name: tail_transport
robot: robots/paper_snake15.yaml
world: worlds/open_floor.yaml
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
        frame: world
        law: min_jerk
        waypoints:
          - { t_s: 12.0, pose: [-1.50, -1.20, 1.46] }
    transitions:
      - { when: "state.limited && state.phase_t > 5.0", next: abort, reason: "input limit tripped" }
      - { timeout_s: 14.0, next: done }
expect: { outcome: passed, max_duration_s: 20 }
