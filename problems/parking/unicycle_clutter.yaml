name: unicycle_clutter
description: "unicycle: through four obstacles (two pillars, a crate, a wall)"
model: unicycle
scene: ../scenes/unicycle_clutter.yaml
horizon: 8
start: [0, 0, 0]
goal: [3, 0, 0]
constraints:
  controls: {v: [-1.5, 1.5], omega: [-3, 3]}
solver: ipopt
