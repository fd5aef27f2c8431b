# A differential-drive robot driven by its wheel speeds (wheel radius r, track b).
name: diff_drive
description: differential drive, wheel speeds as controls
states: [{name: x, unit: m}, {name: y, unit: m}, {name: theta, angle: true}]
controls: [{name: w_right, unit: rad/s}, {name: w_left, unit: rad/s}]
parameters: {r: 0.05, b: 0.3}
affine:
  G:
    w_right: [r/2*cos(theta), r/2*sin(theta), r/b]
    w_left: [r/2*cos(theta), r/2*sin(theta), -r/b]
roles: {path: [x, y], orientation: theta}
