# yaml-language-server: $schema=../../schemas/mission.schema.json
# A small head-pose mission used by the tests: raise the head along waypoints, circle it with a
# Rhai target, then hold. The same mission is written in Rhai in head_circle.rhai.
name: head_circle
robot: ../../missions/robots/paper_snake15.yaml
params:
  k_p: [1.0]
  u_lim: 2.5
stdlib: [units, trajectories]
script: head_circle_lib.rhai
frames:
  pad: { x_m: 0.5, y_m: 0.0, z_m: 0.0, yaw: { deg: 90 } }
phases:
  - name: raise
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: pad
        law: min_jerk
        waypoints:
          - { t_s: 2.0, pose: [0.0, -0.3, 0.15, 0.0, 0.0, 0.0] }
          - { t_s: 4.0, pose: [0.0, -0.3, 0.2, 0.0, { deg: 10 }, 0.0] }
    on_enter: log("raising")
    transitions:
      - when: state.phase_t >= 4.0
        next: circle
      - button: stop
        next: abort
        reason: operator stop
  - name: circle
    controller: head_pose
    modes: { generate: 3 }
    targets:
      head:
        rhai: circle(t, [0.3, 0.0, 0.2], cm(5), 10.0)
    on_tick: |
      mem.ticks = if "ticks" in mem { mem.ticks + 1 } else { 1 };
      if mem.ticks > 1000 { log("long circle") }
    transitions:
      - timeout_s: 10.0
        next: rest
  - name: rest
    controller: hold
    transitions:
      - when: done_resting(state)
        next: done
expect: { outcome: passed, max_duration_s: 30.0 }
# The start posture of missions/worlds/open_floor.yaml (head raised), turned so the head
# starts near the first waypoint with its yaw along +y. (The circle then starts 0.45 m away:
# this mission checks the format and YAML = Rhai, not tracking.)
start:
  frame: world
  base_xy_m: [0.8, -0.528]
  base_yaw: { deg: 90 }
  joints: [0, -0.3, 0, -0.3, 0, 0.7, 0.0, 0.0, 0.4304, 0.0, 0.5997, 0.0, 0.4053, 0.0, -0.035, 0.0, -0.4541, 0.0, -0.5977, 0.0, -0.3788, 0.0, 0.0699, 0.0, 0.4762, 0.0, 0.5936, 0.0, 0.351]
