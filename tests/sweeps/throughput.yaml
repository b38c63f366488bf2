# yaml-language-server: $schema=../../schemas/sweep.schema.json
# Local throughput of `serpens sweep` against --jobs (docs/performance.md): 40 short missions.
#   cargo run --release -- sweep run tests/sweeps/throughput.yaml --out out/throughput --jobs 1
mission: ../../missions/tail_transport.yaml
samples: 40
seed: 1
vary:
  - field: "params.k_p[0]"
    uniform: [0.5, 1.5]
