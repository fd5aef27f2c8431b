name: short_horizon
description: "SRC: the paper's task in T = 2 instead of 20"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 2
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, pi/2]
solver: ipopt

