# Failure mission: a head target far out of reach (2 m up). The controller cannot get there, the
# input limit trips, and the phase's timeout aborts the mission.
name: unreachable
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
phases:
  - name: reach
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: world
        waypoints:
          - { t_s: 1.0, pose: [0.5, 0.0, 2.0, 0.0, 0.0, 0.0] }
    on_abort: log("gave up reaching")
    transitions:
      - when: state.head[2] > 1.9
        next: done
      - timeout_s: 3.0
        next: abort
        reason: the head target is out of reach
expect: { outcome: aborted, max_duration_s: 5.0 }
