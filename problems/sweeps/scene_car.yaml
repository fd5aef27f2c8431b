# Issue 23's study: 5 seeded tasks among three or more obstacles; ipopt and the sinusoid alone
# from their default starts, and the portfolio (ipopt from the initial control, three random
# starts and the sinusoid's plan).  nhplan sweep problems/sweeps/scene_car.yaml --db runs.sqlite
name: scene_car
description: "the kinematic car parking in parallel from random starts in the lane (two parked cars and a kerb)"
problem: ../parking/car_parallel.yaml
seed: 23
samples: 5
axes:
  start.x: {uniform: [0.2, 1.0]}
  start.y: {uniform: [0.4, 0.7]}
  start.theta: {uniform: [-0.2, 0.2]}
planners:
  - ipopt
  - sinusoid
  - {name: best, label: best, settings: {planners: [ipopt], starts: 3, seeded_by: [sinusoid]}}
