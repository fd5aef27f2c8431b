# Constructed here (the paper gives none): a feedback from (23) to the Martinet form (26)
# on a neighbourhood of theta2 = 0.  With z1 = (alpha + 2F beta)/p and u1 = p v2,
# z1' = 1 + 2F (1 - cos theta2) v2 = 1 + (2 sqrt(F) sin(theta2/2))^2 v2.
name: reduced_to_martinet_near_0
paper: "(23) -> (26) near theta2 = 0"
description: (23) is feedback equivalent to Martinet (26) where cos(theta2/2) != 0 (contains theta2 = 0)
source: src_reduced
target: martinet
coordinates:
  z1: (alpha + 2*F*beta)/p
  z2: 2*sqrt(F)*sin(theta2/2)
  z3: beta/p
inputs:
  dbeta: p*v2
  dtheta2: v1/(sqrt(F)*cos(theta2/2))
domain: {nonzero: cos(theta2/2)}
expect: proved
