# The paper's experiment (Sec. 3, 6; Fig. 4): open a self-closing door by pulling its knob with
# the head's hook, enter tail-first while the head keeps the door open, then push through by
# shape fitting while the door rests on the body. Every target is in the door frame (origin at
# the hinge on the floor, x along the closed leaf toward the knob, y toward the inside, z up),
# so the same file works on a slightly different door. Why the start posture is what it is:
# docs/door_pass.md.
name: door_pass
robot: robots/paper_snake15.yaml
world: worlds/paper_door.yaml
params:
  k_p: [0.8]
stdlib: [frames]
frames:
  door: { world: door }
start:
  # A U with head and tail facing the door (Sec. 6): the head arm in front of the knob with the
  # head raised (hook 6 cm short of the knob), the tail arm on the latch side, ready to enter
  # the gap that opens between the leaf and the latch jamb.
  frame: door
  base_xy_m: [0.42, -0.66]
  base_yaw: { deg: 92 }
  joints: [0, -0.3, 0, -0.3, 0, 0.75, 0, 0, 0, 0, 0, 0, 0, 0,
           { deg: 60 }, 0, { deg: 60 }, 0, { deg: 60 }, 0,
           0, 0, 0, 0, 0, 0, 0, 0, 0]
phases:
  # Phase 1 (head pose control, mode set s1): bring the hook to the knob…
  - name: reach
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: door
        law: min_jerk
        waypoints:
          - { t_s: 4.0, pose: [0.42, -0.0827, 0.2653, 0.0, -0.15, { deg: 90 }] }
    transitions:
      - { when: 'state.hook == "engaged"', next: pull }
      - { timeout_s: 6.0, next: abort, reason: "the hook did not catch the knob" }
  # …and pull the door open along an arc about the hinge (the head tip keeps its offset from the
  # hook, so its arc is centred 3.3 cm outside the hinge).
  - name: pull
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: door
        arc:
          center_m: [0.0, -0.0327, 0.0]
          axis: [0.0, 0.0, 1.0]
          radius_m: 0.4219
          from: -0.0949
          to: { rad: -0.88 }
          along_axis_m: 0.2653
          orientation: [0.0, -0.15, { deg: 90 }]
          turn: false
          duration_s: 12.0
          law: min_jerk
    transitions:
      - { when: 'state.hook != "engaged"', next: abort, reason: "lost the knob while pulling" }
      - { timeout_s: 12.5, next: enter }
  # Phase 2 (two-point control): the head holds the door open, the tail goes in. The selection
  # runs over every admissible phase-2 mode, not only Table 3's s2: with s2 the head drifts off
  # the knob before the tail is through (docs/door_pass.md).
  - name: enter
    controller: two_point
    modes: all
    targets:
      head: { hold: true }
      tail:
        frame: door
        law: min_jerk
        waypoints:
          - { t_s: 8.0, pose: [0.55, -0.25, { deg: -90 }] }
          - { t_s: 14.0, pose: [0.25, -0.06, { deg: -90 }] }
          - { t_s: 22.0, pose: [0.20, 0.25, { deg: -90 }] }
    transitions:
      # Losing the knob before the tail is at the doorway lets the door shut in its way: abort.
      # Once the tail is at the doorway the door comes to rest on the body: go on.
      - when: 'state.hook != "engaged" && tail_in_frame(state.frames.door, state.tail)[1] < -0.15'
        next: abort
        reason: "lost the knob before the tail reached the doorway"
      - { when: 'state.hook != "engaged"', next: release }
      - { timeout_s: 23.0, next: release }
  # Phase 3: lower the head (the hook lets go, the door swings onto the tail arm in the
  # doorway) while the body already backs along its own shape, tail first: lowered, the head
  # part reaches further forward than raised, and backing away keeps it off the leaf's outside
  # face (standing still, it would squeeze the leaf against the tail arm)…
  - name: release
    controller: shape_fit
    targets:
      curve: { own_shape: {} }
      speed_m_s: -0.12
    transitions:
      - { timeout_s: 2.0, next: push }
  # …and push through: the body's own shape propagated backwards, tail first (Sec. 3).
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
      # The head pose estimate drifts during shape fitting (no model of the mode there), so the
      # mission pushes for a planned distance along the body's path: 0.08 m/s × 48 s = 3.8 m,
      # the body's length (2.96 m) plus the way from the head to the doorway. Whether the robot
      # is through and the door closed is the simulator's truth, checked by the tests.
      - { timeout_s: 48.0, next: done }
expect: { outcome: passed, max_duration_s: 120 }
