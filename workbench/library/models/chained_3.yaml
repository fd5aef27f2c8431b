# The chained form of order 3 (Murray & Sastry 1993): x1' = v1, x2' = v2, x3' = x2 v1.
name: chained_3
description: chained form of order 3 (driftless normal form of the unicycle)
states: [x1, x2, x3]
controls: [v1, v2]
affine:
  G: {v1: [1, 0, x2], v2: [0, 1, 0]}
