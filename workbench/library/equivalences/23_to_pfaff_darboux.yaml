# The feedback (27) from (23) to the Pfaff-Darboux form (25), away from sin(theta2) = 0.
name: reduced_to_pfaff_darboux
paper: "(23) -> (25) by (27)"
description: (23) is feedback equivalent to Pfaff-Darboux (25) where sin(theta2) != 0
source: src_reduced
target: pfaff_darboux
coordinates:
  z1: alpha/p
  z2: 2*F*cos(theta2)
  z3: -beta/p
inputs:
  dbeta: -p*v2
  dtheta2: -v1/(2*F*sin(theta2))
domain: {nonzero: sin(theta2)}
expect: proved
