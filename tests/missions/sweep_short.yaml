# yaml-language-server: $schema=../../schemas/mission.schema.json
# A short mission for the sweep tests: raise the head 5 cm in 1.5 s on the open floor (it starts
# at x 0.528 m, z 0.263 m). It aborts when the input limit trips, so a small `params.u_lim`
# makes it fail.
name: sweep_short
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
params:
  k_p: [0.5]
  u_lim: 2.0
phases:
  - name: raise
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: world
        law: min_jerk
        waypoints:
          - { t_s: 1.5, pose: [0.528, 0.0, 0.313, 0.0, -0.1, 0.0] }
    transitions:
      - { when: "state.limited", next: abort, reason: "input limit tripped" }
      - { timeout_s: 1.6, next: done }
expect: { outcome: passed, max_duration_s: 5 }
