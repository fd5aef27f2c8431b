# The SRC constraint (21) exactly as printed: the coefficient of theta1' reads
# D + E + F cos(theta2), where dL/dphi' of (19) gives D + E + 2F cos(theta2).
# It is wrong; it exists so that `nhplan check` can show that (22) does not carry it into (23).
name: src_printed_21
description: SRC manipulator with the printed (wrong) constraint (21); for checks only
states: [{name: phi, angle: true}, {name: theta1, angle: true}, {name: theta2, angle: true}]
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
pfaffian:
  A: [[Ib + D + E + 2*F*cos(theta2), D + E + F*cos(theta2), E + F*cos(theta2)]]
  b: [p]
  actuated: [theta1, theta2]
