# A unicycle-like tractor pulling one trailer hitched at its rear axle (hitch length d):
# theta0 the tractor's heading, theta1 the trailer's.
name: car_trailer
description: tractor (unicycle kinematics) with one trailer hitched at the axle
states:
  - {name: x, unit: m}
  - {name: y, unit: m}
  - {name: theta0, angle: true}
  - {name: theta1, angle: true}
controls: [{name: v, unit: m/s}, {name: omega, unit: rad/s}]
parameters:
  d: {value: 0.5, unit: m, description: hitch to trailer axle}
affine:
  G: {v: [cos(theta0), sin(theta0), 0, sin(theta0 - theta1)/d], omega: [0, 0, 1, 0]}
outputs:
  x_t: {formula: x - d*cos(theta1), unit: m}       # the trailer's axle
  y_t: {formula: y - d*sin(theta1), unit: m}
roles: {path: [x, y], orientation: theta0}
drawing:
  tractor: {points: [[x, y], [x + 0.3*cos(theta0), y + 0.3*sin(theta0)]]}
  trailer: {points: [[x, y], [x_t, y_t]]}
bodies:                            # what a scene keeps out: tractor and trailer outlines
  tractor: {box: {center: [x + 0.15*cos(theta0), y + 0.15*sin(theta0)], heading: theta0,
                  length: 0.5, width: 0.3}}
  trailer: {box: {center: [x - (d + 0.1)/2*cos(theta1), y - (d + 0.1)/2*sin(theta1)],
                  heading: theta1, length: d + 0.1, width: 0.3}}
