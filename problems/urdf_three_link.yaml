# A three-link free-floating manipulator described in URDF (configs/robots/three_link.urdf):
# nhplan derives the momentum constraint from the URDF's masses, inertias and joint origins
# (centre of mass at rest, angular momentum p = 0.02) and plans a motion of the base
# orientation and the three joints in T = 20.
name: urdf_three_link
description: three-link free-floating manipulator from URDF, p = 0.02
model:
  urdf: ../configs/robots/three_link.urdf
  base: base_link
  momentum: 0.02
  plane: xy
horizon: 20
start: [0, 0.3, 0.6, 0.4]
goal: [-0.3, 0.9, 0.2, 1.0]
tolerance: 1e-8
solver:
  name: ipopt
  settings: ../configs/ipopt.yaml
planner_settings:
  lji: ../configs/lji.yaml
