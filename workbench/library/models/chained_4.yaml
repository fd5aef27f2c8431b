# The chained form of order 4: x1' = v1, x2' = v2, x3' = x2 v1, x4' = x3 u1.
name: chained_4
description: chained form of order 4 (driftless normal form of the kinematic car)
states: [x1, x2, x3, x4]
controls: [v1, v2]
affine:
  G: {v1: [1, 0, x2, x3], v2: [0, 1, 0, 0]}
