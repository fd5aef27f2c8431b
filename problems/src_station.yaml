# The paper's task (section 4.4) among three obstacles of a scene, kept out of the end
# effector's path.
name: src_station
description: "SRC manipulator, paper section 4.4, among three keep-out zones"
model: {name: src_manipulator, parameters: {p: 0.02}}
scene: scenes/src_station.yaml
horizon: 20
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, pi/2]
initial_control:
  constant: [(pi/6)/20, (pi/2 - pi/8)/20]
tolerance: 1e-8
constraints:
  tolerance: 1e-6
solver:
  name: ipopt
  settings: ../configs/ipopt.yaml
planner_settings:
  lji: {N: 100, degree: 2, max_iter: 40}
