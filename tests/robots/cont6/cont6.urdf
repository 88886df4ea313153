<?xml version="1.0"?>
<robot name="cont6">
  <!-- Test arm: yaw-pitch-pitch and a roll-pitch-roll wrist; j1, j4, j6 are continuous (no limits). -->
  <link name="base_link"/>
  <joint name="j1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="30" velocity="4"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.02 0 0.08" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.025" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.01 0.2" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.03" ixy="0.0" ixz="0" iyy="0.03" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="3"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.01 0 0.1" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0.0005" ixz="0" iyy="0.012" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="j4" type="continuous">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="30" velocity="4"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0.01 0.1" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.006" ixy="0.0" ixz="0" iyy="0.007" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="3"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.005 0 0.05" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0" iyy="0.0012" iyz="0" izz="0.0006"/>
    </inertial>
  </link>
  <joint name="j6" type="continuous">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="30" velocity="4"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.02 0.01 0.03" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0.0001" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/>
    <child link="tool"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
