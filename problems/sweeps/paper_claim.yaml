# 200 seeded random tasks around the paper's (section 4.4): the goal of every coordinate
# drawn within +-0.3 rad of the paper's, all planners on each.  Question: how often, and by
# how much, does the LJI (the paper's inverse, and the energy-aware variant) spend less
# control energy than the sinusoid, and than the IPOPT minimum?
name: paper_claim
description: 200 random goals within 0.3 rad of the paper's, every planner
problem: ../src_paper.yaml
seed: 2026
samples: 200
axes:
  goal.phi: {uniform: [-pi/10 - 0.3, -pi/10 + 0.3]}
  goal.theta1: {uniform: [pi/6 - 0.3, pi/6 + 0.3]}
  goal.theta2: {uniform: [pi/2 - 0.3, pi/2 + 0.3]}
planners: [lji, lji_energy, ipopt, sinusoid]
