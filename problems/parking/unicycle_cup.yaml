name: unicycle_cup
description: "unicycle: out of a cup open behind it, round a post (ipopt's default start is infeasible)"
model: unicycle
scene: ../scenes/unicycle_cup.yaml
horizon: 10
start: [0, 0, 0]
goal: [2.5, 0, 0]
constraints:
  controls: {v: [-1.5, 1.5], omega: [-3, 3]}
solver:
  name: ompl_seed                    # OMPL's path (Reeds-Shepp), repaired by ipopt
  settings: {space: reeds_shepp, turning_radius: 0.3, seed: 1}
planner_settings:
  ipopt: {N: 50, expand: true}
