name: base_rotation_plus_half_pi
description: "SRC: the base turns by +pi/2, the arm returns to its posture"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/8]
goal: [pi/2, 0, pi/8]
solver: ipopt

