# Failure mission: one of each remaining check kind.
name: check_kinds
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - name: hook
    controller: head_pose
    modes: s3
    targets:
      head: { hold: true }
    transitions:
      - when: state.phase_t > deg(1, 2)
        next: pass
  - name: pass
    controller: two_point
    modes: { generate: 0 }
    targets:
      head: { hold: true }
    transitions:
      - timeout_s: 5
        next: push
  - name: push
    controller: two_point
    modes: { generate: 100000 }
    targets:
      head: { hold: true }
