<?xml version="1.0"?>
<robot name="lwr7">
  <!-- LWR-III / LBR-iiwa-7-like 7-DOF S-R-S arm (axes z y z y z y z). Parameters are plausible approximations. -->
  <material name="fndgen_link"><color rgba="0.55 0.62 0.72 1"/></material>
  <material name="fndgen_joint"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="fndgen_tool"><color rgba="0.85 0.15 0.15 1"/></material>
  <material name="fndgen_base"><color rgba="0.3 0.3 0.3 1"/></material>
  <link name="base">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.11"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.010433" ixy="0" ixz="0" iyy="0.010433" iyz="0" izz="0.0128"/>
    </inertial>
  </link>
  <joint name="a1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="176" velocity="1.71"/>
  </joint>
  <link name="link1">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 -0.02 0.12" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.011852" ixy="0" ixz="0" iyy="0.011852" iyz="0" izz="0.005704"/>
    </inertial>
  </link>
  <joint name="a2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="176" velocity="1.71"/>
  </joint>
  <link name="link2">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.02 0.08" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.011852" ixy="0" ixz="0" iyy="0.011852" iyz="0" izz="0.005704"/>
    </inertial>
  </link>
  <joint name="a3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="1.75"/>
  </joint>
  <link name="link3">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.02 0.12" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.010583" ixy="0" ixz="0" iyy="0.010583" iyz="0" izz="0.0045"/>
    </inertial>
  </link>
  <joint name="a4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="100" velocity="2.27"/>
  </joint>
  <link name="link4">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 -0.02 0.08" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.010583" ixy="0" ixz="0" iyy="0.010583" iyz="0" izz="0.0045"/>
    </inertial>
  </link>
  <joint name="a5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="2.44"/>
  </joint>
  <link name="link5">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.19"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 -0.02 0.11" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.0064" ixy="0" ixz="0" iyy="0.0064" iyz="0" izz="0.002571"/>
    </inertial>
  </link>
  <joint name="a6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="38" velocity="3.14"/>
  </joint>
  <link name="link6">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.01 0.01" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.001853" ixy="0" ixz="0" iyy="0.001853" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="a7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="38" velocity="3.14"/>
  </joint>
  <link name="link7">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.039" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.078"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00028" ixy="0" ixz="0" iyy="0.00028" iyz="0" izz="0.00024"/>
    </inertial>
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="link7"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
  </joint>
  <link name="tcp">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.054"/></geometry>
      <material name="fndgen_tool"/>
    </visual>
  </link>
</robot>
