name: pfaff_darboux
description: Pfaff-Darboux normal form (25)
model: pfaff_darboux
horizon: 5
start: [0, 0.3, 0]
goal: [5.5, 0.1, 0.3]
initial_control: {constant: [0.1, 0.1]}
solver: ipopt
