# A parallel-parking-like manoeuvre of the unicycle: sideways by 0.5 m, same heading.
name: unicycle
description: unicycle, sideways shift of 0.5 m with the heading restored
model: unicycle
horizon: 10
start: [0, 0, 0]
goal: [1, 0.5, 0]
initial_control: {fourier: {constant: [0.1, 0.0], sines: [[0.0], [0.1]]}}
solver: ipopt
