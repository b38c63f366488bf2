# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Malformed: `warp` is not a backend.
mission: ../../missions/door_pass.yaml
backend: warp
vary:
  - { field: mission.params.k_v, values: [0.5, 1.0] }
