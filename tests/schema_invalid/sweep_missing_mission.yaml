# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Malformed: `mission` is required.
vary:
  - { field: mission.params.k_v, values: [0.5, 1.0] }
