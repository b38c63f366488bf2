# yaml-language-server: $schema={{SCHEMA}}
# {{NAME}}: raise the head 5 cm from where it is, look left and right, and lower it.
# Docs: docs/missions.md. The head target is written in `head_at_entry`, a frame fixed at the
# head's position and yaw when the phase begins, so no numbers depend on the start posture.
name: {{NAME}}
robot: {{ROBOT}}
world: {{WORLD_OPEN}}
params:
  k_p: [0.5]
phases:
  - name: settle
    controller: hold
    transitions:
      - { timeout_s: 0.5, next: raise }
  # Phase-1 model (head pose control) with Table 3's mode set s1.
  - name: raise
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: head_at_entry          # x, y, z (m), R, P, Y (rad) from the head at entry
        law: min_jerk
        waypoints:
          - { t_s: 2.0, pose: [0.0, 0.0, 0.05, 0.0, 0.0, 0.0] }
          - { t_s: 4.0, pose: [0.0, 0.0, 0.05, 0.0, 0.0, 0.2] }
          - { t_s: 6.0, pose: [0.0, 0.0, 0.05, 0.0, 0.0, -0.2] }
          - { t_s: 7.0, pose: [0.0, 0.0, 0.05, 0.0, 0.0, 0.0] }
    on_exit: 'log("head at z = " + state.head[2])'
    transitions:
      # Abort with a reason rather than run on against the input limit.
      - { when: "state.limited && state.phase_t > 3.0", next: abort, reason: "input limit tripped while raising the head" }
      - { timeout_s: 7.5, next: lower }
  - name: lower
    controller: lower_head            # the head part's pitch joints to 0, the rest held
    targets: { duration_s: 2.0 }
    transitions:
      - { timeout_s: 2.5, next: done }
expect: { outcome: passed, max_duration_s: 15 }
