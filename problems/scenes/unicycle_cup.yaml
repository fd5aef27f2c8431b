# A cup around the unicycle's start, open behind it (towards -x), and a post beyond: the
# straight way to the goal runs through the cup's front wall, the way out is backwards.
name: cup
description: a cup open behind the start, and a post beyond it
obstacles:
  - {name: cup_front, polygon: [[0.45, -0.7], [0.65, -0.7], [0.65, 0.7], [0.45, 0.7]]}
  - {name: cup_top, polygon: [[-0.5, 0.5], [0.45, 0.5], [0.45, 0.7], [-0.5, 0.7]]}
  - {name: cup_bottom, polygon: [[-0.5, -0.7], [0.45, -0.7], [0.45, -0.5], [-0.5, -0.5]]}
  - {name: post, circle: {center: [1.6, 0.3], radius: 0.25}}
