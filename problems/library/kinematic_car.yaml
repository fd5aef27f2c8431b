# The kinematic car moves 2 m ahead and 0.5 m sideways, heading and steering restored.
name: kinematic_car
description: kinematic car, lane change of 0.5 m over 2 m
model: {name: kinematic_car, parameters: {L: 0.5}}
horizon: 10
start: [0, 0, 0, 0]
goal: [2, 0.5, 0, 0]
initial_control: {fourier: {constant: [0.2, 0.0], sines: [[0.0], [0.1]]}}
solver: ipopt
