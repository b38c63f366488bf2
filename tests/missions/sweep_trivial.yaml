# yaml-language-server: $schema=../../schemas/mission.schema.json
# The trivial mission of the sweep overhead measurement (docs/performance.md): one control cycle
# of holding still on the open floor.
name: sweep_trivial
robot: ../../missions/robots/paper_snake15.yaml
world: ../../missions/worlds/open_floor.yaml
phases:
  - name: hold
    controller: hold
    transitions:
      - { timeout_s: 0.1, next: done }
expect: { outcome: passed, max_duration_s: 1 }
