# yaml-language-server: $schema=../../../schemas/mission.schema.json
# The forms of the mission format that cannot stand together with every_field.yaml's: the door
# start (instead of a start posture), a robot's mode set with a fallback. tests/validation_fields.rs
# counts their fields for the mission format and mutates their numbers as it does every_field.yaml's.
name: alternatives
robot: robots/every_field.yaml
world: worlds/every_field.yaml
start:
  door: { hook_gap_m: 0.06 }
phases:
  - name: settle
    controller: hold
    transitions:
      - { timeout_s: 0.5, next: reach }
  - name: reach
    controller: head_pose
    modes: { set: s1, otherwise: { generate: 2 } }
    targets:
      head: { hold: true }
    transitions:
      - { timeout_s: 0.5, next: done }
