# Nearly reactionless motion: the arm moves to a new configuration while the spacecraft's
# attitude stays within 2 degrees of where it started (qw >= cos(1 deg), a smooth form of
# the bound on the rotation angle from the identity, scaled by 1e4) and ends where it started.
name: reactionless_arm3
description: "3-joint arm on a 100 kg cube: new joint configuration, base attitude within 2 deg"
model: {name: space_arm3}
horizon: 20
start: [1, 0, 0, 0, 0, 0.5, 1.0]
goal: [1, 0, 0, 0, 1.0, -0.3, 1.4]
tolerance: 1e-8
constraints:
  path:
    - {name: attitude_bound, formula: 1e4*(qw - cos(pi/180))}
solver:
  name: ipopt
  # the exact Hessian here: quasi-Newton stalls at the bound (a worse local minimum)
  settings: {N: 40, time_limit: 120}
