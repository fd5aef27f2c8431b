# Attitude change by joint cycles with a 7-joint arm: the KUKA LBR iiwa 14 on a 400 kg
# satellite turns it by 2 degrees about z (yaw) and returns to its start configuration.
name: reorient_iiwa14
description: "KUKA LBR iiwa 14 on a 400 kg satellite: turn it 2 deg about z, joints back at the start"
model: {name: space_iiwa14}
horizon: 30
start: [1, 0, 0, 0, 0, 0.6, 0, -1.2, 0, 0.8, 0]
goal: [cos(pi/180), 0, 0, sin(pi/180), 0, 0.6, 0, -1.2, 0, 0.8, 0]
tolerance: 1e-8
solver:
  name: ipopt
  # quasi-Newton: the exact Hessian of a spatial model's dynamics is costly to build and evaluate
  settings: {N: 40, time_limit: 120, ipopt: {hessian_approximation: limited-memory}}
