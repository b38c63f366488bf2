# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Malformed: `random` is not a design.
mission: ../../missions/door_pass.yaml
design: random
vary:
  - { field: mission.params.k_v, values: [0.5, 1.0] }
