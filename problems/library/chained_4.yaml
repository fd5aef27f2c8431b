name: chained_4
description: chained form of order 4
model: chained_4
horizon: 5
start: [0, 0, 0, 0]
goal: [1, 0, 0, 0.3]
initial_control: {fourier: {constant: [0.2, 0.0], sines: [[0.0], [0.2]]}}
solver: ipopt
