# Three gates 4 m apart (SPEC section 3); same physics and MPC as paper.yaml.
seed: 0
env:
  n_gates: 3
  gate_pivot_m: [2.0, 0.0, 3.0]
  gate_spacing_m: 4.0
