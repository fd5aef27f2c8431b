# Tractor and trailer move 2 m ahead and 0.5 m sideways, both headings restored.
name: car_trailer
description: tractor with one trailer, lane change of 0.5 m over 2 m
model: car_trailer
horizon: 10
start: [0, 0, 0, 0]
goal: [2, 0.5, 0, 0]
initial_control: {fourier: {constant: [0.2, 0.0], sines: [[0.0], [0.1]]}}
solver: ipopt
