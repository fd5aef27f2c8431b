# Issue 23's study: 10 seeded tasks among three or more obstacles; ipopt and the sinusoid alone
# from their default starts, and the portfolio (ipopt from the initial control, three random
# starts and the sinusoid's plan).  nhplan sweep problems/sweeps/scene_unicycle.yaml --db runs.sqlite
name: scene_unicycle
description: "random goals beyond four obstacles (two pillars, a crate, a wall)"
problem: ../parking/unicycle_clutter.yaml
seed: 23
samples: 10
axes:
  goal.x: {uniform: [2.7, 3.3]}
  goal.y: {uniform: [-0.3, 0.3]}
  goal.theta: {uniform: [-0.5, 0.5]}
planners:
  - ipopt
  - sinusoid
  - {name: best, label: best, settings: {planners: [ipopt], starts: 3, seeded_by: [sinusoid]}}
