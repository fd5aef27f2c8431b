name: car_perpendicular
description: "kinematic car: reverse into a 1.0 m perpendicular bay"
model: kinematic_car
scene: ../scenes/parking_perpendicular.yaml
horizon: 10
start: [-1.5, 0.4, 0, 0]             # in the aisle
goal: [0, -1.0, pi/2, 0]             # rear first into the bay, facing out
constraints:
  states: {delta: [-0.6, 0.6]}
  controls: {v: [-1, 1], omega: [-1, 1]}
solver: ipopt
