# The motion planning task of §4.4 of the paper (Tchon & Ratajczak):
# the SRC free-floating manipulator with conserved angular momentum p = 0.02
# moves from q0 = (0, 0, pi/8) to qd = (-pi/10, pi/6, pi/2) in T = 20,
# q = (phi, theta1, theta2): base orientation and the two joint angles.
name: src_paper
description: SRC manipulator, paper section 4.4
model:
  name: src_manipulator
  parameters:
    p: 0.02          # conserved angular momentum; the other parameters keep their defaults
horizon: 20
start: [0, 0, pi/8]
goal: [-pi/10, pi/6, pi/2]
# The paper does not say where its Jacobian algorithm starts.  Default here: the
# constant joint velocities that would carry (theta1, theta2) straight from start
# to goal, (pi/6)/20 and (pi/2 - pi/8)/20.  It is a regular control (nhplan singular).
initial_control:
  constant: [(pi/6)/20, (pi/2 - pi/8)/20]
tolerance: 1e-8
solver:
  name: ipopt
  settings: ../configs/ipopt.yaml
# Settings of the other planners, used with --solver NAME (and by nhplan compare).
planner_settings:
  lji: ../configs/lji.yaml
