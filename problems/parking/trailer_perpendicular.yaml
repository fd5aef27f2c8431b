name: trailer_perpendicular
description: "car with trailer: reverse the trailer into a 1.0 m perpendicular bay"
model: car_trailer
scene: ../scenes/parking_perpendicular.yaml
horizon: 12
start: [-1.2, 0.4, 0, 0]
goal: [0, -0.6, pi/2, pi/2]          # trailer first, the tractor's front at the bay's mouth
constraints:
  controls: {v: [-1, 1], omega: [-1.5, 1.5]}
solver: ipopt
