name: new_task
description: "SRC: T = 10 from (0.2, -0.5, pi/3) to (0, pi/4, 2 pi/3), no initial control (the issue's task)"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 10
start: [0.2, -0.5, pi/3]
goal: [0, pi/4, 2*pi/3]
solver: ipopt

