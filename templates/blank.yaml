# yaml-language-server: $schema={{SCHEMA}}
# {{NAME}}: a blank mission. It holds the start posture for a second and is done.
# Docs: docs/missions.md (every field), docs/stdlib.md (the script API).
# Check it with `serpens check {{FILE}}`, look at it with `serpens preview {{FILE}}`,
# run it with `serpens run {{FILE}}`.
name: {{NAME}}
robot: {{ROBOT}}       # the robot description (relative to this file)
world: {{WORLD_OPEN}}  # the simulator's world: walls, doors, the start posture
params:
  k_p: [0.5]           # feedback gain of the head/tail target (0 = open loop)
phases:
  - name: wait
    controller: hold   # keep the posture the phase began with
    on_enter: 'log("holding for 1 s")'
    transitions:
      - { timeout_s: 1.0, next: done }
expect: { outcome: passed, max_duration_s: 5 }   # what `serpens test` checks
