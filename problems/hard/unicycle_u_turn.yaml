name: unicycle_u_turn
description: "unicycle: turn around on the spot (heading +pi, through cos(theta) = 0)"
model: unicycle
horizon: 10
start: [0, 0, 0]
goal: [0, 0, pi]
solver: ipopt

