name: small_momentum
description: "SRC: the paper's task with p = 0.001"
model: {name: src_manipulator, parameters: {p: 0.001}}
horizon: 20
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, pi/2]
solver: ipopt

