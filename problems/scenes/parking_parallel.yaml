# Parallel parking (in the style of Bench-MR's parking scenarios): a slot of 1.6 m between
# two parked cars (0.8 m x 0.4 m), against a kerb 0.1 m below them.
name: parallel parking
description: a 1.6 m slot between two parked cars against a kerb
obstacles:
  - {name: car_behind, polygon: [[-2.0, -0.4], [-1.2, -0.4], [-1.2, 0.0], [-2.0, 0.0]]}
  - {name: car_ahead, polygon: [[0.4, -0.4], [1.2, -0.4], [1.2, 0.0], [0.4, 0.0]]}
  - {name: kerb, polygon: [[-3.0, -0.8], [3.0, -0.8], [3.0, -0.5], [-3.0, -0.5]]}
