<?xml version="1.0"?>
<!-- The SRC free-floating space manipulator of the paper (Tchon & Ratajczak, section 4.1)
     with nhplan's default parameters: a base of mass M = 60.017 kg and inertia Ib = 2.384
     kg m^2 with joint 1 at its centre of mass, and two links of masses m1 = 4.5, m2 = 1.5
     (point masses d1 = 0.313, d2 = 0.287 from their joints), lengths l1 = 0.619, l2 = 0.6.
     Planar in xy; joint axes along z.  nhplan: model: {urdf: src.urdf, momentum: 0.02} -->
<robot name="src">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="60.017"/>
      <inertia ixx="2.0" ixy="0" ixz="0" iyy="2.0" iyz="0" izz="2.384"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.313 0 0" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.287 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="tool"/>
  <joint name="theta1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="theta2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.619 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
</robot>
