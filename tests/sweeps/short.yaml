# yaml-language-server: $schema=../../schemas/sweep.schema.json
# A small sweep for the tests: a few cases of a 1.6 s mission. A small input limit fails the
# mission, a negative gain is an invalid case; the start moves along a line.
mission: ../missions/sweep_short.yaml
samples: 6
seed: 3
vary:
  - field: params.u_lim
    values: [0.02, 2.0]
  - field: "params.k_p[0]"
    values: [0.5, 1.0, -1.0]
  - name: shift_m
    uniform: [-0.1, 0.1]
derive:
  - field: robot_start.base_xy_m[0]
    expr: "shift_m"
  - field: robot_start.base_xy_m[1]
    expr: "2.0 * shift_m"
