name: trailer_angled
description: "car with trailer: forward into a narrow bay at 60 degrees"
model: car_trailer
scene: ../scenes/parking_angled.yaml
horizon: 10
start: [-1.6, 0.5, 0, 0]
goal: [0.0, -0.5, -pi/3, -pi/3]
constraints:
  controls: {v: [-1, 1], omega: [-1.5, 1.5]}
solver: ipopt
