# Issue 23's study: 5 seeded tasks among three or more obstacles; ipopt and the sinusoid alone
# from their default starts, and the portfolio (ipopt from the initial control, three random
# starts and the sinusoid's plan).  nhplan sweep problems/sweeps/scene_src.yaml --db runs.sqlite
name: scene_src
description: "the SRC's end effector among three keep-out zones, random goals within 0.3 rad of the paper's"
problem: ../src_station.yaml
seed: 23
samples: 5
axes:
  goal.phi: {uniform: [-pi/10 - 0.3, -pi/10 + 0.3]}
  goal.theta1: {uniform: [pi/6 - 0.3, pi/6 + 0.3]}
  goal.theta2: {uniform: [pi/2 - 0.3, pi/2 + 0.3]}
planners:
  - ipopt
  - sinusoid
  - {name: best, label: best, settings: {planners: [ipopt], starts: 3, seeded_by: [sinusoid]}}
