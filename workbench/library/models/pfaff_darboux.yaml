# The Pfaff-Darboux normal form (25) of section 4.3.
name: pfaff_darboux
description: Pfaff-Darboux normal form (25)
states: [z1, z2, z3]
controls: [v1, v2]
affine:
  f: [1, 0, 0]
  G: {v1: [0, 1, 0], v2: [z2, 0, 1]}
