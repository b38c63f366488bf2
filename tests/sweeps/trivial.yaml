# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Per-case overhead of `serpens sweep` (docs/performance.md): many cases of a one-cycle mission.
#   cargo run --release -- sweep run tests/sweeps/trivial.yaml --out out/trivial --jobs 1
mission: ../missions/sweep_trivial.yaml
samples: 200
seed: 1
vary:
  - field: params.k_v
    uniform: [0.5, 1.5]
