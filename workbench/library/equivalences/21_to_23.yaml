# (21), derived from the Lagrangian (19), with the change of coordinates (22) gives (23).
name: joint_to_reduced
paper: "(21), (22) -> (23)"
description: the joint system of the derived momentum constraint, through (22), is (23)
source: src_manipulator          # q = (phi, theta1, theta2), u = (dtheta1, dtheta2)
target: src_reduced              # z = (alpha, beta, theta2), v = (dbeta, dtheta2)
coordinates:                     # (22)
  alpha: (Ib + D + E)*phi + (D + E)*theta1 + E*theta2 + F*sin(theta2)
  beta: phi + theta1
  theta2: theta2
inputs:                          # the joint velocities for given beta' and theta2'
  dtheta1: ((Ib + D + E + 2*F*cos(theta2))*dbeta - p + (E + F*cos(theta2))*dtheta2)/Ib
  dtheta2: dtheta2
expect: proved
