# A perpendicular bay (in the style of Bench-MR's parking scenarios): 1.0 m wide between two
# parked cars, a wall behind it, the aisle 1.6 m wide with a wall across it.
name: perpendicular bay
description: a 1.0 m bay between two parked cars, walls behind it and across the aisle
obstacles:
  - {name: car_left, polygon: [[-0.9, -1.2], [-0.5, -1.2], [-0.5, -0.4], [-0.9, -0.4]]}
  - {name: car_right, polygon: [[0.5, -1.2], [0.9, -1.2], [0.9, -0.4], [0.5, -0.4]]}
  - {name: back_wall, polygon: [[-2.5, -1.6], [2.5, -1.6], [2.5, -1.3], [-2.5, -1.3]]}
  - {name: aisle_wall, polygon: [[-2.5, 1.2], [2.5, 1.2], [2.5, 1.5], [-2.5, 1.5]]}
