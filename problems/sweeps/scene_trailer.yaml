# Issue 23's study: 5 seeded tasks among three or more obstacles; ipopt and the sinusoid alone
# from their default starts, and the portfolio (ipopt from the initial control, three random
# starts and the sinusoid's plan).  nhplan sweep problems/sweeps/scene_trailer.yaml --db runs.sqlite
name: scene_trailer
description: "the car with trailer parking in parallel from random starts (two parked cars and a kerb)"
problem: ../parking/trailer_parallel.yaml
seed: 23
samples: 5
axes:
  start.x: {uniform: [0.5, 1.1]}
  start.y: {uniform: [0.4, 0.7]}
  start.theta0: {uniform: [-0.15, 0.15]}
planners:
  - ipopt
  - sinusoid
  - {name: best, label: best, settings: {planners: [ipopt], starts: 3, seeded_by: [sinusoid]}}
