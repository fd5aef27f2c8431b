name: car_perpendicular
description: "kinematic car: forward into a 1.0 m perpendicular bay"
model: kinematic_car
scene: ../scenes/parking_perpendicular.yaml
horizon: 8
start: [-1.8, 0.6, 0, 0]             # in the aisle
goal: [0, -0.45, -pi/2, 0]           # nose first into the bay, 0.2 m from the back wall
constraints:
  states: {delta: [-0.6, 0.6]}
  controls: {v: [-1, 1], omega: [-1, 1]}
solver: ipopt
