# Attitude change by joint cycles: the 3-joint arm on a 100 kg cube turns the spacecraft
# by 10 degrees about its x axis (roll) and returns to its start configuration.  The
# quaternion is (qw, qx, qy, qz); [cos(a/2), sin(a/2), 0, 0] is a rotation by a about x.
name: reorient_arm3
description: "3-joint arm on a 100 kg cube: turn the spacecraft 10 deg about x, joints back at the start"
model: {name: space_arm3}
horizon: 20
start: [1, 0, 0, 0, 0, 0.5, 1.0]
goal: [cos(pi/36), sin(pi/36), 0, 0, 0, 0.5, 1.0]
tolerance: 1e-8
solver:
  name: ipopt
  # quasi-Newton: the exact Hessian of a spatial model's dynamics is costly to build and evaluate
  settings: {N: 50, ipopt: {hessian_approximation: limited-memory}}
