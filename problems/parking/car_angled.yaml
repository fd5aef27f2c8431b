name: car_angled
description: "kinematic car: forward into a narrow bay at 60 degrees"
model: kinematic_car
scene: ../scenes/parking_angled.yaml
horizon: 8
start: [-1.5, 0.2, 0, 0]             # in the aisle, 0.35 m above the parked cars
goal: [-0.125, -0.5835, -pi/3, 0]    # the car's box centred in the bay
constraints:
  states: {delta: [-0.6, 0.6]}
  controls: {v: [-1, 1], omega: [-1, 1]}
solver: ipopt
