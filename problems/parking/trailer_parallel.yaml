name: trailer_parallel
description: "car with trailer: reverse into a 1.6 m parallel slot against a kerb"
model: car_trailer
scene: ../scenes/parking_parallel.yaml
horizon: 10
start: [0.8, 0.5, 0, 0]
goal: [-0.3, -0.2, 0, 0]             # tractor and trailer centred in the slot
constraints:
  controls: {v: [-1, 1], omega: [-1.5, 1.5]}
solver: ipopt
