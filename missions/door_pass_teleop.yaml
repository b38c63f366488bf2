# yaml-language-server: $schema=../schemas/mission.schema.json
# The teleoperated variant of door_pass.yaml, as in the paper's experiment (Sec. 6): the
# operator's gamepad gives the targets' rates (K_p = 0) and switches the phases. In tests a
# scripted operator drives it (missions/operator/door_pass_teleop.yaml).
# The paper's experiment (Sec. 3, 6; Fig. 4): open a self-closing door by pulling its knob with
# the head's hook, enter tail-first while the head keeps the door open, then push through by
# shape fitting while the door rests on the body. Every target is in the door frame (origin at
# the hinge on the floor, x along the closed leaf toward the knob, y toward the inside, z up),
# so the same file works on a slightly different door. Why the start posture is what it is:
# docs/door_pass.md.
name: door_pass_teleop
robot: robots/paper_snake15.yaml
world: worlds/paper_door.yaml
params:
  k_p: [0.0]
stdlib: [frames]
frames:
  door: { world: door }
start:
  # A U with head and tail facing the door (Sec. 6): the head arm in front of the knob with the
  # head raised (hook 6 cm short of the knob), the tail arm on the latch side, ready to enter
  # the gap that opens between the leaf and the latch jamb.
  frame: door
  base_xy_m: [0.42, -0.66]
  base_yaw: { deg: 90 }
  joints: [0, -0.3, 0, -0.3, 0, 0.75, 0, 0, 0, 0, 0, 0, 0, 0,
           { deg: 60 }, 0, { deg: 60 }, 0, { deg: 60 }, 0,
           0, 0, 0, 0, 0, 0, 0, 0, 0]
phases:
  - name: reach
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: door
        teleop:
          x: { axis: left_x, rate: 0.03 }
          y: { axis: left_y, rate: 0.03 }
          z: { axis: right_y, rate: 0.02 }
    transitions:
      - { button: next, next: pull }
      - { button: stop, next: abort, reason: "operator stop" }
  - name: pull
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: door
        teleop:
          x: { axis: left_x, rate: 0.03 }
          y: { axis: left_y, rate: 0.03 }
          z: { axis: right_y, rate: 0.02 }
    transitions:
      - { button: next, next: enter }
      - { button: stop, next: abort, reason: "operator stop" }
  - name: enter
    controller: two_point
    # Every admissible phase-2 mode, as in door_pass.yaml (docs/door_pass.md).
    modes: all
    targets:
      head: { hold: true }
      tail:
        frame: door
        teleop:
          x: { axis: left_x, rate: 0.05 }
          y: { axis: left_y, rate: 0.05 }
    transitions:
      - { button: next, next: release }
      - { button: stop, next: abort, reason: "operator stop" }
  # Lower the head while backing along the body's own shape (as in door_pass.yaml: the lowered
  # head part must not come forward onto the leaf's outside face).
  - name: release
    controller: shape_fit
    targets:
      curve: { own_shape: {} }
      speed_m_s: -0.12
    transitions:
      - { button: next, next: push }
      - { button: stop, next: abort, reason: "operator stop" }
  - name: push
    controller: shape_fit
    targets:
      # Beyond the tail the path undulates (Sec. 4.1: passive wheels need an undulating curve),
      # so the body keeps going once all of it has left its own shape's bends.
      curve:
        own_shape:
          extend: { serpenoid: { amplitude_per_m: 3.0, spatial_frequency_rad_m: 6.283 } }
      speed_m_s: -0.08
    transitions:
      - { button: done, next: done }
      - { button: stop, next: abort, reason: "operator stop" }
      - { timeout_s: 90.0, next: abort, reason: "did not get through the doorway" }
expect: { outcome: passed, max_duration_s: 150 }
