<?xml version="1.0"?>
<!-- A planar free-floating manipulator with three links (the library's three_link model):
     base M = 60 kg, Ib = 2.4 kg m^2, joint 1 at 0.3 m from the base's centre of mass;
     links of 3, 2, 1 kg, lengths 0.5, 0.45, 0.3 m, uniform rods (centre of mass at half
     length, I = m l^2 / 12 about z; their inertias about x and y do not enter planar motion).
     nhplan: model: {urdf: three_link.urdf, momentum: 0.02} -->
<robot name="three_link">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="1.9" ixy="0" ixz="0" iyy="1.7" iyz="0" izz="2.4"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0625" iyz="0" izz="0.0625"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.03375" iyz="0" izz="0.03375"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.0075"/>
    </inertial>
  </link>
  <link name="gripper"/>
  <joint name="theta1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="1"/>
  </joint>
  <joint name="theta2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="1"/>
  </joint>
  <joint name="theta3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="1"/>
  </joint>
  <joint name="gripper_joint" type="fixed">
    <parent link="link3"/>
    <child link="gripper"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
