# End-effector goal in the inertial frame: the 3-joint arm puts its tip at a point in space
# while the spacecraft's attitude stays within 8 degrees of where it started
# (qw >= cos(4 deg), the formula scaled by 1e3).  The tip's orientation is left free: this
# arm's links, the bus's centre and the yaw axis lie in one plane, so the poses it reaches
# are a 5-dimensional set (the centre of mass has no component along the pitch axes in the
# tip's frame), and a full pose is generically out of reach.  Full poses need a 6-joint
# arm or a tree that is not planar (tests/test_spatial_goals.py plans one).
name: ee_pose_arm3
description: "3-joint arm on a 100 kg cube: the tip at a point, base attitude within 8 deg"
model: {name: space_arm3}
horizon: 20
start: [1, 0, 0, 0, 0, 0.5, 1.0]
goal:
  end_effector: {position: [0.50, 0.25, 1.36]}
tolerance: 1e-8
constraints:
  path:
    - {name: attitude_bound, formula: 1e3*(qw - cos(pi/45))}
solver:
  name: ipopt
  settings: {N: 40, ipopt: {hessian_approximation: limited-memory}}
