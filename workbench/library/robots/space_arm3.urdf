<?xml version="1.0"?>
<!-- A 3-joint arm on a 100 kg cube spacecraft (1 m edge, uniform: I = m a^2 / 6).
     Joint 1 turns about the bus's z axis (yaw), joints 2 and 3 about y (pitch); the links are
     uniform cylinders of radius 0.05 m: 0.3 m / 3 kg, 0.6 m / 4 kg, 0.5 m / 2 kg.
     The end effector is the tool frame at the end of link 3. -->
<robot name="space_arm3">
  <link name="bus">
    <visual><geometry><box size="1 1 1"/></geometry></visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="100"/>
      <inertia ixx="16.6667" ixy="0" ixz="0" iyy="16.6667" iyz="0" izz="16.6667"/>
    </inertial>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="bus"/><child link="link1"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="20" velocity="0.5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.024375" ixy="0" ixz="0" iyy="0.024375" iyz="0" izz="0.00375"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="0.5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.1225" ixy="0" ixz="0" iyy="0.1225" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.6" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="0.5"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.042917" ixy="0" ixz="0" iyy="0.042917" iyz="0" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="link3"/><child link="tool"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
