# The 10-degree reorientation of reorient_arm3.yaml with a keep-out sphere for the end
# effector (an antenna where the unconstrained plan's tool passes half way).
name: keep_out_arm3
description: "3-joint arm on a 100 kg cube: turn the spacecraft 10 deg about x around a keep-out sphere"
model: {name: space_arm3}
horizon: 20
start: [1, 0, 0, 0, 0, 0.5, 1.0]
goal: [cos(pi/36), sin(pi/36), 0, 0, 0, 0.5, 1.0]
tolerance: 1e-8
constraints:
  path:
    - {name: antenna, sphere: {center: [0.456, 0.006, -0.064], radius: 0.1}}   # of (x_e, y_e, z_e)
solver:
  name: ipopt
  settings: {N: 50, ipopt: {hessian_approximation: limited-memory}}
