name: base_rotation_plus_pi
description: "SRC: the base turns by +pi"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/8]
goal: [pi, 0, pi/8]
solver: ipopt

