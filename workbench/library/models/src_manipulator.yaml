# The SRC free-floating space manipulator (Tchon & Ratajczak, sections 4.1-4.2):
# a base and two links in the plane, the centre of mass at rest, angular momentum p.
name: src_manipulator
description: SRC free-floating manipulator, joint coordinates (phi, theta1, theta2)
states:
  - {name: phi, angle: true}          # base orientation
  - {name: theta1, angle: true}
  - {name: theta2, angle: true}
controls: [{name: dtheta1, unit: rad/s}, {name: dtheta2, unit: rad/s}]
parameters:     # SI units; values of a public implementation of the same model (NOTES.md)
  M: {value: 60.017, unit: kg, description: base mass}
  m1: {value: 4.5, unit: kg}
  m2: {value: 1.5, unit: kg}
  l1: {value: 0.619, unit: m}
  l2: {value: 0.6, unit: m}
  d1: {value: 0.313, unit: m, description: joint 1 to the centre of mass of link 1}
  d2: {value: 0.287, unit: m}
  Ib: {value: 2.384, unit: kg m^2, description: base inertia}
  p: {value: 0.02, sign: nonzero, unit: kg m^2/s, description: conserved angular momentum}
named:          # the coefficients (20)
  mc: {formula: M + m1 + m2, sign: positive}
  D: {formula: (m1*m2*(l1 - d1)^2 + M*(m1*d1^2 + m2*l1^2))/mc, sign: positive}
  E: {formula: (M + m1)*m2*d2^2/mc, sign: positive}
  F: {formula: (m1*m2*(l1 - d1)*d2 + M*m2*l1*d2)/mc, sign: positive}
lagrangian:     # (19); the centre-of-mass term (mc/2)(x'^2 + y'^2) drops out of dL/dphi'
  energy: >-
    Ib*dphi^2/2 + D*(dphi + dtheta1)^2/2 + E*(dphi + dtheta1 + dtheta2)^2/2
    + F*cos(theta2)*(dphi + dtheta1)*(dphi + dtheta1 + dtheta2)
  momentum: {coordinate: phi, value: p}        # gives (21), correctly derived
  actuated: [theta1, theta2]
outputs:
  x_e: {formula: l1*cos(theta1) + l2*cos(theta1 + theta2), unit: m}   # end effector, base frame
  y_e: {formula: l1*sin(theta1) + l2*sin(theta1 + theta2), unit: m}
  alpha: (Ib + D + E)*phi + (D + E)*theta1 + E*theta2 + F*sin(theta2)  # (22)
  beta: phi + theta1
roles: {path: [x_e, y_e], orientation: phi}
drawing:
  base: {points: [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]], closed: true}
  arm: {points: [[0, 0], [l1*cos(theta1), l1*sin(theta1)], [x_e, y_e]]}
feedbacks:
  pfaff_darboux:            # (27) o (22), valid where sin(theta2) != 0
    description: (22) then (27), to the Pfaff-Darboux form (25)
    coordinates: {z1: alpha/p, z2: 2*F*cos(theta2), z3: -beta/p}
    inputs: induced          # the input transformation the coordinates induce
    domain: {nonzero: sin(theta2)}
    charts: {s: sign(sin(theta2)), j: floor(theta2/(2*pi) + 1/2)}
    inverse:
      theta2: 2*pi*j + s*acos(z2/(2*F))
      phi: (p*z1 + (D + E)*p*z3 - E*theta2 - F*sin(theta2))/Ib
      theta1: -p*z3 - phi
