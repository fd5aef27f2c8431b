# The unicycle (a differential-drive robot): position (x, y), heading theta,
# forward speed v and turning rate omega; it cannot move sideways.
name: unicycle
description: unicycle / differential-drive robot
states: [{name: x, unit: m}, {name: y, unit: m}, {name: theta, angle: true}]
controls: [{name: v, unit: m/s}, {name: omega, unit: rad/s}]
affine:
  G: {v: [cos(theta), sin(theta), 0], omega: [0, 0, 1]}
roles: {path: [x, y], orientation: theta}
drawing:
  body: {points: [[x + 0.15*cos(theta), y + 0.15*sin(theta)],
                  [x - 0.1*cos(theta) - 0.08*sin(theta), y - 0.1*sin(theta) + 0.08*cos(theta)],
                  [x - 0.1*cos(theta) + 0.08*sin(theta), y - 0.1*sin(theta) - 0.08*cos(theta)]],
         closed: true}
bodies:                            # what a scene keeps out: a disc around the drawn triangle
  base: {circle: {center: [x, y], radius: 0.16}}
feedbacks:
  chained_3:                       # the classical one, valid where cos(theta) != 0
    coordinates: {x1: x, x2: tan(theta), x3: y}
    inputs: {v: v1/cos(theta), omega: v2*cos(theta)^2}
    domain: {nonzero: cos(theta)}
    charts: {k: floor(theta/pi + 1/2)}
    inverse: {x: x1, y: x3, theta: atan(x2) + pi*k}
