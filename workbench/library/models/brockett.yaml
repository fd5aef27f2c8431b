# Brockett's nonholonomic integrator: z' = x u2 - y u1 (twice the area swept by (x, y)).
name: brockett
description: Brockett's nonholonomic integrator
states: [x, y, z]
controls: [u1, u2]
affine:
  G: {u1: [1, 0, -y], u2: [0, 1, x]}
roles: {path: [x, y]}
feedbacks:
  chained_3:                       # a global change of coordinates, u unchanged
    coordinates: {x1: x, x2: y, x3: (x*y - z)/2}
    inputs: {u1: v1, u2: v2}
    inverse: {x: x1, y: x2, z: x1*x2 - 2*x3}
