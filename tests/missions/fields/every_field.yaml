# yaml-language-server: $schema=../../../schemas/mission.schema.json
# Every field of the mission format at least once, angles in each of their forms (a number,
# { deg }, { rad }). tests/cli/validation_fields.rs sets every number in this file, in
# robots/every_field.yaml and in worlds/every_field.yaml to NaN, ±inf and a value out of its
# range, and checks that each one is refused with its position.
name: every_field
hardware: false
robot: robots/every_field.yaml
world: worlds/every_field.yaml
params:
  k_p: [0.5]
  k_v: 1.0
  t_sigma_s: 1.0
  u_lim: 2.0
  c_yaw_rad: 1.1
  c_pitch_rad: 1.3
  w_v: [1.5, 0.002, 3.0e8]
  t_s: 0.1
  candidates: 5
  parallel: false
  eta_method: analytic
  fd_step_rad: 1.0e-6
  blend_in_s: 0.8
stdlib: [trajectories]
script: every_field.rhai
frames:
  door: { world: door }
  fixed: { x_m: 0.5, y_m: -0.2, z_m: 0.0, yaw: { deg: 10 } }
  turned: { x_m: 0.1, yaw: { rad: 0.2 } }
start:
  frame: fixed
  base_xy_m: [0.1, 0.2]
  base_yaw: 0.3
  joints: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
phases:
  - name: settle
    controller: hold
    on_enter: mem.ticks = 0
    on_tick: mem.ticks = mem.ticks + 1
    on_exit: log("settled")
    on_abort: log("aborted")
    transitions:
      - { timeout_s: 0.5, next: reach }
      - { button: stop, next: abort, reason: "operator stop" }
      - { when: "state.phase_t > 100.0", next: abort }
  - name: reach
    controller: head_pose
    modes: { generate: 2 }
    targets:
      head:
        frame: door
        law: linear
        waypoints:
          - { t_s: 0.0, pose: [0.5, 0.0, 0.2, 0.0, 0.0, { deg: 90 }] }
          - { t_s: 2.0, pose: [0.6, 0.1, 0.2, 0.0, { rad: 0.1 }, 1.6] }
    transitions:
      - { timeout_s: 2.0, next: circle }
  - name: circle
    controller: two_point
    modes: s2
    targets:
      head:
        frame: turned
        arc:
          center_m: [0.478, 0.0, 0.0]
          axis: [0.0, 0.0, 1.0]
          radius_m: 0.05
          from: 0.0
          to: { deg: 90 }
          along_axis_m: 0.26
          orientation: [0.0, { rad: -0.1 }, { deg: 0 }]
          turn: false
          duration_s: 5.0
          law: min_jerk
      tail: { rhai: "tail_at(t)" }
    transitions:
      - { timeout_s: 5.0, next: drive }
  - name: drive
    controller: head_pose
    modes: s1
    targets:
      head:
        teleop:
          x: { axis: left_y, rate: 0.02 }
    transitions:
      - { timeout_s: 1.0, next: rest }
  - name: rest
    controller: head_pose
    modes: all
    targets:
      head: { hold: true }
    transitions:
      - { timeout_s: 1.0, next: wave }
  - name: wave
    controller: shape_fit
    targets:
      speed_m_s: 0.05
      curve:
        serpenoid:
          amplitude_per_m: 2.0
          spatial_frequency_rad_m: 6.0
          phase: { deg: 30 }
          bias_per_m: 0.1
          plane: yaw
    transitions:
      - { timeout_s: 1.0, next: bend }
  - name: bend
    controller: shape_fit
    targets:
      speed_m_s: -0.02
      curve:
        start_s_m: 0.1
        segments:
          - { length_m: 0.5, kappa_yaw_per_m: 1.0, kappa_pitch_per_m: 0.0 }
          - { length_m: 1.0 }
    transitions:
      - { timeout_s: 1.0, next: follow }
  - name: follow
    controller: shape_fit
    targets:
      speed_m_s: 0.05
      curve:
        own_shape:
          extend:
            segments:
              - { length_m: 0.4, kappa_pitch_per_m: 0.5 }
    transitions:
      - { timeout_s: 1.0, next: fold }
  - name: fold
    controller: joint_pose
    targets:
      joints:
        to: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        duration_s: 2.0
        law: linear
    transitions:
      - { timeout_s: 2.0, next: nudge_joint }
  - name: nudge_joint
    controller: joint_pose
    targets:
      joints: { move: { "7": 0.1 }, duration_s: 1.0 }
    transitions:
      - { timeout_s: 1.0, next: lower }
  - name: lower
    controller: lower_head
    targets: { duration_s: 1.0 }
    transitions:
      - { timeout_s: 1.0, next: done }
expect: { outcome: passed, max_duration_s: 60 }
estimate: measured
