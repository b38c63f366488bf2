# yaml-language-server: $schema=../schemas/mission.schema.json
# missions/door_pass.yaml set up for the physics backend (docs/physics.md, "door_pass on the
# physics backend"): the same phases, targets and door library, on the paper robot with its
# servos stiffened to 200 N·m/rad (robots/paper_snake15_stiff.yaml: at the default 60 the raised
# head sags past the hook's capture distance), and the head estimate driven by the measured joint
# motion (`estimate: measured`), which follows joints that lag their goals under load. On the
# kinematic simulator it passes as door_pass.yaml does; on the physics backend the pull opens
# the door, but the robot does not get through in the truth (docs/physics.md says why).
name: door_pass_physics
robot: robots/paper_snake15_stiff.yaml
world: worlds/paper_door.yaml
params:
  k_p: [0.8]
stdlib: [door]
# The joints lag under load on the physics backend: integrate what they did, not what they were told.
estimate: measured
start:
  # A U with head and tail facing the door (Sec. 6): the head arm in front of the knob with the
  # head raised, the hook 6 cm short of the knob, the tail arm on the free-edge side.
  door: { hook_gap_m: 0.06 }
phases:
  # Phase 1 (head pose control, Table 3's mode set s1; a robot whose file has no s1 selects over
  # five admissible phase-1 modes as different as possible): bring the hook to the knob…
  - name: reach
    controller: head_pose
    modes: { set: s1, otherwise: { generate: 5 } }
    on_enter: mem.door = door_reach_enter(mem, state)
    targets:
      head: { rhai: "door_reach(t, mem.door)" }
    transitions:
      - { when: 'state.hook == "engaged"', next: centre }
      - { when: 'state.phase_t >= door_reach_s(mem.door) + 1.0', next: search }
  # …and if it has not caught it, sweep across where it should be, at two depths.
  - name: search
    controller: head_pose
    modes: { set: s1, otherwise: { generate: 5 } }
    on_enter: mem.door = door_search_enter(mem.door, state)
    targets:
      head: { rhai: "door_search(t, mem.door)" }
    transitions:
      - { when: 'state.hook == "engaged"', next: centre }
      - when: 'state.phase_t >= door_search_s(mem.door)'
        next: abort
        reason: "the hook did not catch the knob (searched across it at two depths)"
  # Caught: but where along the leaf the knob is, the hook knows only to within its capture
  # distance, and that is the radius of the pull arc. Feel for it: along the leaf until the
  # hook loses it, back across it until it loses it on the other side, then to the middle.
  - name: centre
    controller: head_pose
    modes: { set: s1, otherwise: { generate: 5 } }
    on_enter: mem.door = door_centre_enter(mem.door, state)
    on_tick: mem.door = door_centre_tick(mem.door, state)
    targets:
      head: { rhai: "door_centre(t, mem.door)" }
    transitions:
      - { when: 'door_centred(mem.door, state)', next: pull }
      # Out of time: pull from where the hook has it, or reach for it again.
      - { when: 'state.phase_t >= door_centre_s(mem.door) && state.hook == "engaged"', next: pull }
      - { when: 'state.phase_t >= door_centre_s(mem.door)', next: recapture }
  # Pull the door open along the knob's arc about the hinge, corrected by where the hook found
  # the knob.
  - name: pull
    controller: head_pose
    modes: { set: s1, otherwise: { generate: 5 } }
    on_enter: mem.door = door_pull_enter(mem.door, state)
    targets:
      head: { rhai: "door_pull(t, mem.door)" }
    transitions:
      - when: 'state.hook != "engaged" && mem.door.tries >= 1'
        next: abort
        reason: "lost the knob while pulling, again after a recapture"
      - { when: 'state.hook != "engaged"', next: recapture }
      - { when: 'state.phase_t >= door_pull_s(mem.door) + 0.5', next: enter }
  # A knob lost while pulling: the door closes; back off and reach for it again.
  - name: recapture
    controller: head_pose
    modes: { set: s1, otherwise: { generate: 5 } }
    on_enter: mem.door = door_recapture_enter(mem.door, state)
    targets:
      head: { rhai: "door_back_off(t, mem.door)" }
    transitions:
      - { when: 'state.phase_t >= door_back_off_s(mem.door)', next: reach }
  # Phase 2 (two-point control): the head holds the door open, the tail goes in. The selection
  # runs over every admissible phase-2 mode, not only Table 3's s2: with s2 the head drifts off
  # the knob before the tail is through (docs/door_pass.md).
  - name: enter
    controller: two_point
    modes: all
    on_enter: mem.door = door_enter_enter(mem.door, state)
    on_tick: mem.door = door_enter_tick(mem.door, state)
    targets:
      head: { hold: true }
      tail: { rhai: "door_tail(t, mem.door)" }
    transitions:
      # A knob lost on the way hands the door over to the body early: the leaf comes to rest on
      # the tail arm and the tail keeps to its path. If the body is not in the leaf's way half
      # a second after the loss, the door shuts in front of the tail: abort.
      - when: 'door_shut_out(mem.door)'
        next: abort
        reason: "lost the knob before the body was in the leaf's way"
      - { when: 'state.phase_t >= door_tail_s(mem.door) + 1.0', next: release }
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
      # mission pushes for a planned distance along the body's path: the body's length plus the
      # way from the head to beyond the doorway. Whether the robot is through and the door
      # closed is the simulator's truth, checked by the tests.
      - { when: 'state.phase_t >= door_push_s(mem.door)', next: done }
expect: { outcome: passed, max_duration_s: 150 }
