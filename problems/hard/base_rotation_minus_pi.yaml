name: base_rotation_minus_pi
description: "SRC: the base turns by -pi from rest (the issue's task)"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/8]
goal: [-pi, 0, pi/8]
solver: ipopt
initial_control: {constant: [0, 0]}
