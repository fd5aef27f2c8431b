# A narrow angled bay (in the style of Bench-MR's parking scenarios): bays at 60 degrees to
# the aisle, 0.56 m apart across (0.16 m either side of a 0.4 m car), cars parked on both
# sides, a wall behind, a pillar at the aisle's far side.
name: angled bay
description: a narrow bay at 60 degrees between two parked cars
obstacles:
  - {name: car_left, polygon: [[-0.277, -1.046], [-0.677, -0.354], [-1.023, -0.554], [-0.623, -1.246]]}
  - {name: car_right, polygon: [[1.023, -1.046], [0.623, -0.354], [0.277, -0.554], [0.677, -1.246]]}
  - {name: back_wall, polygon: [[-2.5, -1.8], [2.5, -1.8], [2.5, -1.45], [-2.5, -1.45]]}
  - {name: pillar, circle: {center: [0.6, 1.0], radius: 0.15}}
