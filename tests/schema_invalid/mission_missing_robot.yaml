# yaml-language-server: $schema=../../schemas/mission.schema.json
# Malformed: `robot` is required.
name: bad
phases:
  - { name: a, controller: hold }
