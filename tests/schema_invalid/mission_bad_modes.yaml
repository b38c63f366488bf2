# yaml-language-server: $schema=../../schemas/mission.schema.json
# Malformed: a mode set is a name or { generate: k }, not a number.
name: bad
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - { name: a, controller: head_pose, modes: 3, targets: { head: { hold: true } } }
