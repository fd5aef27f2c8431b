name: goal_near_singular
description: "SRC: the paper's task with the goal at theta2 = 0.05, close to sin(theta2) = 0"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, 0.05]
solver: ipopt

