# A 2-D grid over the goal's joint angles (phi as in the paper): where does each planner
# succeed, and what does the minimum energy look like over (theta1, theta2)?
name: goal_grid
description: goal (theta1, theta2) on a 7 x 7 grid, phi = -pi/10
problem: ../src_paper.yaml
axes:
  goal.theta1: {linspace: [-0.6, 1.2, 7]}
  goal.theta2: {linspace: [0.0, 1.8, 7]}
planners: [lji, ipopt, sinusoid]
