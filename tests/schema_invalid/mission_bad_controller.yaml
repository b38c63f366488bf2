# yaml-language-server: $schema=../../schemas/mission.schema.json
# Malformed: `walk` is not a controller.
name: bad
robot: ../../missions/robots/paper_snake15.yaml
phases:
  - { name: a, controller: walk }
