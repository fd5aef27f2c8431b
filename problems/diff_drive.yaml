# A robot of your own: the model is a file (configs/models/diff_drive.yaml), not code.
name: diff_drive
description: differential drive, 1 m ahead and 0.3 m to the left, heading restored
model: {file: ../configs/models/diff_drive.yaml, parameters: {r: 0.05}}
horizon: 10
start: [0, 0, 0]
goal: [1, 0.3, 0]
initial_control: {fourier: {constant: [2, 2], sines: [[1], [-1]]}}
solver: ipopt
