# The SRC manipulator in the coordinates (alpha, beta, theta2) of (22): system (23).
name: src_reduced
description: SRC manipulator in the coordinates (alpha, beta, theta2) of (22), system (23)
states: [alpha, beta, {name: theta2, angle: true}]
controls: [{name: dbeta, unit: rad/s}, {name: dtheta2, unit: rad/s}]
parameters:
  M: 60.017
  m1: 4.5
  m2: 1.5
  l1: 0.619
  l2: 0.6
  d1: 0.313
  d2: 0.287
  Ib: 2.384
  p: {value: 0.02, sign: nonzero}
named:
  mc: {formula: M + m1 + m2, sign: positive}
  D: {formula: (m1*m2*(l1 - d1)^2 + M*(m1*d1^2 + m2*l1^2))/mc, sign: positive}
  E: {formula: (M + m1)*m2*d2^2/mc, sign: positive}
  F: {formula: (m1*m2*(l1 - d1)*d2 + M*m2*l1*d2)/mc, sign: positive}
affine:                          # (23)
  f: [p, 0, 0]
  G: {dbeta: [-2*F*cos(theta2), 1, 0], dtheta2: [0, 0, 1]}
outputs:                         # the inverse of (22)
  phi: {formula: (alpha - (D + E)*beta - E*theta2 - F*sin(theta2))/Ib, unit: rad}
  theta1: {formula: beta - phi, unit: rad}
  x_e: {formula: l1*cos(theta1) + l2*cos(theta1 + theta2), unit: m}
  y_e: {formula: l1*sin(theta1) + l2*sin(theta1 + theta2), unit: m}
roles: {path: [x_e, y_e], orientation: phi}
feedbacks:
  pfaff_darboux:                 # (27)
    description: (27), to the Pfaff-Darboux form (25)
    coordinates: {z1: alpha/p, z2: 2*F*cos(theta2), z3: -beta/p}
    inputs: {dbeta: -p*v2, dtheta2: -v1/(2*F*sin(theta2))}
    domain: {nonzero: sin(theta2)}
    charts: {s: sign(sin(theta2)), j: floor(theta2/(2*pi) + 1/2)}
    inverse: {alpha: p*z1, beta: -p*z3, theta2: 2*pi*j + s*acos(z2/(2*F))}
