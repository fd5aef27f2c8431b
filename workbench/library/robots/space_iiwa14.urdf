<?xml version="1.0"?>
<!-- A KUKA LBR iiwa 14 R820 (7 joints) on a 400 kg satellite bus (1.2 m cube, uniform:
     I = m a^2 / 6), mounted at the centre of the bus's +z face.  The arm's parameters are
     KUKA's as published by the Explicit robotics library (explicit-robotics.github.io,
     "Kuka LBR iiwa14"): the joint axes and the points on them, the centres of mass and
     masses of the seven links, and their principal moments of inertia, all in the zero
     configuration, whose frame is aligned with the principal axes.  The link frames here
     sit at the joint points with the base's orientation, so every origin below is the
     difference of two published points.  The tool frame is 0.0464 m beyond joint 7 (the
     media flange, 1.306 m above the arm's base).  The base plate (link 0) is massless. -->
<robot name="space_iiwa14">
  <link name="bus">
    <visual><geometry><box size="1.2 1.2 1.2"/></geometry></visual>
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="400"/>
      <inertia ixx="96" ixy="0" ixz="0" iyy="96" iyz="0" izz="96"/></inertial>
  </link>
  <joint name="mount" type="fixed"><parent link="bus"/><child link="iiwa_link_0"/>
    <origin xyz="0 0 0.6" rpy="0 0 0"/></joint>
  <link name="iiwa_link_0"/>
  <joint name="a1" type="revolute"><parent link="iiwa_link_0"/><child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1525" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="1.4"/></joint>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 -0.014 0.102" rpy="0 0 0"/><mass value="6.404"/>
      <inertia ixx="0.069" ixy="0" ixz="0" iyy="0.071" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="a2" type="revolute"><parent link="iiwa_link_1"/><child link="iiwa_link_2"/>
    <origin xyz="0 -0.013 0.2075" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="1.4"/></joint>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0 0.016 0.064" rpy="0 0 0"/><mass value="7.89"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="a3" type="revolute"><parent link="iiwa_link_2"/><child link="iiwa_link_3"/>
    <origin xyz="0 0.013 0.2325" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="1.4"/></joint>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0.019 0.098" rpy="0 0 0"/><mass value="2.54"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.06"/></inertial>
  </link>
  <joint name="a4" type="revolute"><parent link="iiwa_link_3"/><child link="iiwa_link_4"/>
    <origin xyz="0 0.011 0.1875" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="1.4"/></joint>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 -0.02 0.086" rpy="0 0 0"/><mass value="4.82"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="a5" type="revolute"><parent link="iiwa_link_4"/><child link="iiwa_link_5"/>
    <origin xyz="0 -0.011 0.2125" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="1.4"/></joint>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0 -0.013 0.066" rpy="0 0 0"/><mass value="1.76"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="a6" type="revolute"><parent link="iiwa_link_5"/><child link="iiwa_link_6"/>
    <origin xyz="0 -0.062 0.1875" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="1.4"/></joint>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0.06 0.016" rpy="0 0 0"/><mass value="2.5"/>
      <inertia ixx="0.007" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.005"/></inertial>
  </link>
  <joint name="a7" type="revolute"><parent link="iiwa_link_6"/><child link="iiwa_link_7"/>
    <origin xyz="0 0.062 0.0796" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="1.4"/></joint>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.011" rpy="0 0 0"/><mass value="0.42"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0005"/></inertial>
  </link>
  <joint name="flange" type="fixed"><parent link="iiwa_link_7"/><child link="tool"/>
    <origin xyz="0 0 0.0464" rpy="0 0 0"/></joint>
  <link name="tool"/>
</robot>
