# yaml-language-server: $schema=../../schemas/mission.schema.json
# Malformed: an angle is a number, { deg } or { rad }; not { degrees }.
name: bad
robot: ../../missions/robots/paper_snake15.yaml
start: { base_xy_m: [0, 0], base_yaw: { degrees: 90 } }
phases:
  - { name: a, controller: hold }
