# yaml-language-server: $schema=../../schemas/mission.schema.json
# Malformed: `hardware` is a boolean.
name: bad
hardware: "yes"
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - { name: a, controller: hold }
