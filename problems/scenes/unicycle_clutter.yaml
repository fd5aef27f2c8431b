# Four obstacles between the unicycle's start (0, 0) and its goal (3, 0).
name: clutter
description: two pillars, a crate and a wall segment across the way
obstacles:
  - {name: pillar_a, circle: {center: [0.8, 0.05], radius: 0.25}}
  - {name: pillar_b, circle: {center: [2.2, -0.1], radius: 0.25}}
  - {name: crate, polygon: [[1.3, 0.35], [1.8, 0.35], [1.8, 0.8], [1.3, 0.8]]}
  - {name: wall, polygon: [[1.35, -0.9], [1.65, -0.9], [1.65, -0.2], [1.35, -0.2]]}
