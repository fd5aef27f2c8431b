name: across_theta2_zero
description: "SRC: theta2 from -pi/4 to pi/4, through the singular set sin(theta2) = 0"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, -pi/4]
goal: [-pi/10, pi/6, pi/4]
solver: ipopt

