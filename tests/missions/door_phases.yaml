# yaml-language-server: $schema=../../schemas/mission.schema.json
# The paper's door-passing motion (Sec. 3, Fig. 4) as a test mission: every controller kind and
# target kind the door needs. The real missions live in missions/; this one checks the format.
name: door_phases
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/paper_door.yaml
stdlib: [door, units]
frames:
  door: { world: door }        # hinge on the floor, +x along the closed leaf, robot at y < 0
phases:
  # Phase 1 (head pose control): bring the hook in front of the knob, then pull the door open
  # along an arc about the hinge.
  - name: approach
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: door
        waypoints:
          - { t_s: 8.0, pose: [0.47, -0.05, 0.25, 0.0, 0.0, { deg: 90 }] }
    transitions:
      - when: state.hook == "engaged"
        next: pull
      - timeout_s: 20.0
        next: abort
        reason: the hook did not catch the knob
  - name: pull
    controller: head_pose
    modes: s1
    targets:
      head:
        frame: door
        arc:
          center_m: [0.0, 0.0, 0.25]
          axis: [0.0, 0.0, -1.0]      # opening turns the leaf towards the robot
          radius_m: 0.47
          from: 0.0
          to: { deg: 60 }
          orientation: [0.0, 0.0, { deg: 90 }]
          duration_s: 10.0
          law: min_jerk
    on_exit: log("door open")
    transitions:
      - when: state.hook == "free"
        next: abort
        reason: lost the knob while pulling
      - timeout_s: 10.0
        next: enter
  # Phase 2 (two-point control): the head keeps the door open, the tail goes in first.
  - name: enter
    controller: two_point
    modes: s2
    targets:
      head: { hold: true }
      tail:
        frame: door
        waypoints:
          - { t_s: 30.0, pose: [0.25, 0.3, { deg: 90 }] }
    transitions:
      - button: next
        next: push
      - timeout_s: 40.0
        next: push
  # Phase 3 (shape fitting): the body follows its own shape backwards and pushes the leaf.
  - name: push
    controller: shape_fit
    targets:
      curve:
        own_shape:
          extend:
            serpenoid: { amplitude_per_m: 2.0, spatial_frequency_rad_m: 6.0 }
      speed_m_s: -0.02              # negative: tail first
    on_abort: log("aborted while pushing")
    transitions:
      - when: state.sim_truth.passed
        next: done
      - timeout_s: 120.0
        next: abort
        reason: did not pass the door
expect: { outcome: passed, max_duration_s: 250.0 }
