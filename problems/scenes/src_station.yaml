# Three keep-out zones around the SRC's workspace (the end effector is kept out): an
# antenna and a solar-array hinge that the paper's minimum-energy path crosses, and a
# thruster it passes near.
name: station
description: an antenna, an array hinge and a thruster beside the arm
obstacles:
  - {name: antenna, circle: {center: [0.4, 1.0], radius: 0.15}}
  - {name: hinge, circle: {center: [-0.3, 1.2], radius: 0.1}}
  - {name: thruster, circle: {center: [-0.7, 0.3], radius: 0.1}}
