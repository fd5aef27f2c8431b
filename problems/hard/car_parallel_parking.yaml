name: car_parallel_parking
description: "kinematic car: 0.5 m sideways, no net advance"
model: kinematic_car
horizon: 10
start: [0, 0, 0, 0]
goal: [0, 0.5, 0, 0]
solver: ipopt

