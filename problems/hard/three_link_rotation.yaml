name: three_link_rotation
description: "three-link arm: the base turns by -pi/4 while the arm stretches"
model: {name: three_link, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/4, pi/4]
goal: [-pi/4, pi/6, pi/8, pi/8]
solver: ipopt

