name: chained_3
description: chained form of order 3
model: chained_3
horizon: 5
start: [0, 0, 0]
goal: [1, 0, 0.5]
initial_control: {fourier: {constant: [0.2, 0.0], sines: [[0.0], [0.2]]}}
solver: ipopt
