# +-5 % on the SRC's masses (uniform, seeded): a grasped payload, fuel used.
seed: 1
draws: 100
parameters:
  M: {uniform: 0.05, relative: true}
  m1: {uniform: 0.05, relative: true}
  m2: {uniform: 0.05, relative: true}
