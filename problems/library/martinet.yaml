name: martinet
description: Martinet normal form (26)
model: martinet
horizon: 5
start: [0, 0.2, 0]
goal: [5.5, 0.1, 0.3]
initial_control: {constant: [0.1, 0.1]}
solver: ipopt
