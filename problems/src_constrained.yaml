# The paper's task (section 4.4) with constraints that every unconstrained plan violates:
# a joint limit on theta1, actuator limits on both joints, and a keep-out circle for the
# end effector (e.g. an antenna next to the arm), which every unconstrained path crosses.
name: src_constrained
description: "SRC manipulator, paper section 4.4, with a joint limit, actuator limits and a keep-out zone"
model: {name: src_manipulator, parameters: {p: 0.02}}
horizon: 20
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, pi/2]
initial_control:
  constant: [(pi/6)/20, (pi/2 - pi/8)/20]
tolerance: 1e-8
constraints:
  states: {theta1: [-0.5, 1.6]}
  controls: {dtheta1: [-0.25, 0.25], dtheta2: [-0.25, 0.25]}
  path:
    - {name: keep_out, circle: {center: [0.4, 1.0], radius: 0.15}}
  tolerance: 1e-6
solver:
  name: ipopt
  settings: ../configs/ipopt.yaml
planner_settings:
  # degree 2: the controls are linear on each interval (bounded exactly by their
  # Bernstein coefficients, the interval ends); max_iter per start (the constrained LJI
  # tries several starts)
  lji: {N: 100, degree: 2, max_iter: 40}
