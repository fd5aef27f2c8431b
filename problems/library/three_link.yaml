# The three-link free-floating manipulator: the base turns by -pi/10 while the arm
# moves from a folded to a stretched posture, angular momentum p = 0.02.
name: three_link
description: three-link free-floating manipulator, base reorientation with an arm motion
model: {name: three_link, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/4, pi/4]
goal: [-pi/10, pi/6, pi/8, pi/8]
initial_control: {constant: [(pi/6)/20, (pi/8 - pi/4)/20, (pi/8 - pi/4)/20]}
solver: ipopt
