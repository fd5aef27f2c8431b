# Brockett's integrator from the origin to (0, 0, 1): the minimum energy is 2 pi |z| / T
# (a circle of area 1/2 in the (x, y) plane), a closed form the tests check.
name: brockett
description: Brockett's integrator, pure lift along z
model: brockett
horizon: 1
start: [0, 0, 0]
goal: [0, 0, 1]
initial_control: {fourier: {constant: [0.1, 0.2], cosines: [[0.3], [0.1]], sines: [[0.2], [0.4]]}}
solver: ipopt
