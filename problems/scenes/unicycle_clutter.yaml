# Four obstacles between the unicycle's start (0, 0) and its goal (3, 0): the straight line
# runs through the first pillar and the second.
name: clutter
description: two pillars, a crate and a wall segment across the way
obstacles:
  - {name: pillar_a, circle: {center: [0.8, 0.1], radius: 0.25}}
  - {name: pillar_b, circle: {center: [2.3, -0.1], radius: 0.2}}
  - {name: crate, polygon: [[1.3, 0.45], [1.8, 0.45], [1.8, 0.9], [1.3, 0.9]]}
  - {name: wall, polygon: [[1.35, -0.9], [1.65, -0.9], [1.65, -0.3], [1.35, -0.3]]}
