name: trailer_perpendicular
description: "car with trailer: nose first into a 1.0 m perpendicular bay, the trailer following"
model: car_trailer
scene: ../scenes/parking_perpendicular.yaml
horizon: 12
start: [-1.8, 0.6, 0, 0]             # in the aisle
goal: [0, -0.75, -pi/2, -pi/2]       # tractor 0.15 m from the back wall, trailer in the bay's mouth
constraints:
  controls: {v: [-1, 1], omega: [-1.5, 1.5]}
solver: ipopt
