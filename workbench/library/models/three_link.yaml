# A planar free-floating manipulator with three links (the paper's conclusion: more on-board
# redundancy), centre of mass at rest, angular momentum p conserved.  Joint 1 sits r0 from
# the base's centre of mass on its axis; link i has mass mi, inertia Ii, length li, and its
# centre of mass di from its inner joint.  The energy is written with the absolute angles.
name: three_link
description: free-floating planar manipulator with three links (base + 3 revolute joints)
states:
  - {name: phi, angle: true}
  - {name: theta1, angle: true}
  - {name: theta2, angle: true}
  - {name: theta3, angle: true}
controls: [{name: dtheta1, unit: rad/s}, {name: dtheta2, unit: rad/s}, {name: dtheta3, unit: rad/s}]
parameters:
  M: 60.0
  Ib: 2.4
  r0: 0.3
  m1: 3.0
  m2: 2.0
  m3: 1.0
  l1: 0.5
  l2: 0.45
  l3: 0.3
  d1: 0.25
  d2: 0.225
  d3: 0.15
  I1: 0.0625         # m l^2 / 12, uniform rods
  I2: 0.03375
  I3: 0.0075
  p: {value: 0.02, sign: nonzero}
named:
  mt: {formula: M + m1 + m2 + m3, sign: positive}
  a1: phi + theta1                       # absolute link angles and rates
  a2: a1 + theta2
  a3: a2 + theta3
  w1: dphi + dtheta1
  w2: w1 + dtheta2
  w3: w2 + dtheta3
  # centre-of-mass velocities of the links relative to the base's centre of mass
  v1x: -r0*sin(phi)*dphi - d1*sin(a1)*w1
  v1y: r0*cos(phi)*dphi + d1*cos(a1)*w1
  v2x: -r0*sin(phi)*dphi - l1*sin(a1)*w1 - d2*sin(a2)*w2
  v2y: r0*cos(phi)*dphi + l1*cos(a1)*w1 + d2*cos(a2)*w2
  v3x: -r0*sin(phi)*dphi - l1*sin(a1)*w1 - l2*sin(a2)*w2 - d3*sin(a3)*w3
  v3y: r0*cos(phi)*dphi + l1*cos(a1)*w1 + l2*cos(a2)*w2 + d3*cos(a3)*w3
  vcx: (m1*v1x + m2*v2x + m3*v3x)/mt     # the system's centre of mass, relative
  vcy: (m1*v1y + m2*v2y + m3*v3y)/mt
lagrangian:        # kinetic energy with the centre of mass at rest (Koenig's theorem)
  energy: >-
    (Ib*dphi^2 + I1*w1^2 + I2*w2^2 + I3*w3^2)/2
    + (m1*(v1x^2 + v1y^2) + m2*(v2x^2 + v2y^2) + m3*(v3x^2 + v3y^2))/2
    - mt*(vcx^2 + vcy^2)/2
  momentum: {coordinate: phi, value: p}
  actuated: [theta1, theta2, theta3]
outputs:           # the tip of link 3 in the base frame
  x_e: {formula: r0 + l1*cos(theta1) + l2*cos(theta1 + theta2) + l3*cos(theta1 + theta2 + theta3), unit: m}
  y_e: {formula: l1*sin(theta1) + l2*sin(theta1 + theta2) + l3*sin(theta1 + theta2 + theta3), unit: m}
roles: {path: [x_e, y_e], orientation: phi}
drawing:
  base: {points: [[-0.25, -0.25], [0.35, -0.25], [0.35, 0.25], [-0.25, 0.25]], closed: true}
  arm: {points: [[r0, 0], [r0 + l1*cos(theta1), l1*sin(theta1)],
                 [r0 + l1*cos(theta1) + l2*cos(theta1 + theta2), l1*sin(theta1) + l2*sin(theta1 + theta2)],
                 [x_e, y_e]]}
