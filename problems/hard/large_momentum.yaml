name: large_momentum
description: "SRC: the paper's task with p = 0.2 (the drift turns the base by about a radian)"
model: {name: src_manipulator, parameters: {p: 0.2}}
horizon: 20
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, pi/2]
solver: ipopt

