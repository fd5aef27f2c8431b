# The kinematic car (bicycle model): rear axle at (x, y), heading theta, steering angle
# delta, wheelbase L; controls: forward speed v and steering rate omega.
name: kinematic_car
description: kinematic car (bicycle model) with the steering angle as a state
states:
  - {name: x, unit: m}
  - {name: y, unit: m}
  - {name: theta, angle: true}
  - {name: delta, angle: true}
controls: [{name: v, unit: m/s}, {name: omega, unit: rad/s}]
parameters:
  L: {value: 0.5, unit: m, description: wheelbase}
affine:
  G: {v: [cos(theta), sin(theta), tan(delta)/L, 0], omega: [0, 0, 0, 1]}
domain: {nonzero: cos(delta)}      # tan(delta) has its pole at delta = pi/2 (the wheel across)
roles: {path: [x, y], orientation: theta}
drawing:
  body: {points: [[x, y], [x + L*cos(theta), y + L*sin(theta)]]}
  wheel: {points: [[x + L*cos(theta) - 0.08*cos(theta + delta), y + L*sin(theta) - 0.08*sin(theta + delta)],
                   [x + L*cos(theta) + 0.08*cos(theta + delta), y + L*sin(theta) + 0.08*sin(theta + delta)]]}
bodies:                            # what a scene keeps out: the car's outline, 0.15 m overhangs
  car: {box: {center: [x + L/2*cos(theta), y + L/2*sin(theta)], heading: theta,
              length: L + 0.3, width: 0.4}}
feedbacks:
  chained_4:                       # Murray & Sastry, valid where cos(theta) cos(delta) != 0
    coordinates: {x1: x, x2: tan(delta)/(L*cos(theta)^3), x3: tan(theta), x4: y}
    inputs: induced
    domain: {nonzero: cos(theta)*cos(delta)}
    charts: {k: floor(theta/pi + 1/2), j: floor(delta/pi + 1/2)}
    inverse:
      x: x1
      y: x4
      theta: atan(x3) + pi*k
      delta: atan(L*x2*cos(theta)^3) + pi*j
