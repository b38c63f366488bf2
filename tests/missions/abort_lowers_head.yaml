# yaml-language-server: $schema=../../schemas/mission.schema.json
# Failure mission: the head is raised and the phase aborts with no on_abort of its own, so the
# runtime's default on_abort holds still and lowers the head.
name: abort_lowers_head
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
phases:
  - name: hold_raised
    controller: head_pose
    modes: s1
    targets:
      head: { hold: true }
    transitions:
      - timeout_s: 1.0
        next: abort
        reason: planned abort with the head raised
expect: { outcome: aborted, max_duration_s: 5.0 }
