# The constraint (21) as printed (coefficient of theta1' D + E + F cos theta2) does not
# become (23) under (22): this check must be refuted.
name: printed_joint_to_reduced
paper: "(21) as printed, (22) -> (23)"
description: the joint system of the printed constraint (21) becomes (23) under (22)
source: src_printed_21
target: src_reduced
coordinates:
  alpha: (Ib + D + E)*phi + (D + E)*theta1 + E*theta2 + F*sin(theta2)
  beta: phi + theta1
  theta2: theta2
inputs:
  dtheta1: ((Ib + D + E + 2*F*cos(theta2))*dbeta - p + (E + F*cos(theta2))*dtheta2)/Ib
  dtheta2: dtheta2
expect: refuted
