# yaml-language-server: $schema=../../schemas/mission.schema.json
# Malformed: `controler` is not a phase field.
name: bad
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - { name: a, controler: hold }
