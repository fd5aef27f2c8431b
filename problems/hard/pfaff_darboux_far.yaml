name: pfaff_darboux_far
description: "Pfaff-Darboux form (25): a long displacement in z1 and z3"
model: pfaff_darboux
horizon: 5
start: [0, 0.3, 0]
goal: [3, -0.5, 2]
solver: ipopt

