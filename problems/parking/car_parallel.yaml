name: car_parallel
description: "kinematic car: reverse into a 1.6 m parallel slot against a kerb"
model: kinematic_car
scene: ../scenes/parking_parallel.yaml
horizon: 8
start: [0.5, 0.5, 0, 0]              # in the lane beside the car ahead
goal: [-0.65, -0.2, 0, 0]            # the car's box centred in the slot
constraints:
  states: {delta: [-0.6, 0.6]}
  controls: {v: [-1, 1], omega: [-1, 1]}
solver: ipopt
