<?xml version="1.0"?>
<robot name="upper17">
  <!-- Humanoid upper body (Rollin' Justin-like): 3-DOF torso + two 7-DOF LWR-like arms. Z up. -->
  <material name="fndgen_link"><color rgba="0.55 0.62 0.72 1"/></material>
  <material name="fndgen_joint"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="fndgen_tool"><color rgba="0.85 0.15 0.15 1"/></material>
  <material name="fndgen_base"><color rgba="0.3 0.3 0.3 1"/></material>
  <link name="base">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.8"/></geometry>
      <material name="fndgen_link"/>
    </visual>
  </link>
  <joint name="torso1" type="revolute">
    <parent link="base"/>
    <child link="torso_link1"/>
    <origin xyz="0 0 0.8" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="300" velocity="1.5"/>
  </joint>
  <link name="torso_link1">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.09" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.135"/>
    </inertial>
  </link>
  <joint name="torso2" type="revolute">
    <parent link="torso_link1"/>
    <child link="torso_link2"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" effort="300" velocity="1.5"/>
  </joint>
  <link name="torso_link2">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.169333" ixy="0" ixz="0" iyy="0.169333" iyz="0" izz="0.072"/>
    </inertial>
  </link>
  <joint name="torso3" type="revolute">
    <parent link="torso_link2"/>
    <child link="chest"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="300" velocity="1.5"/>
  </joint>
  <link name="chest">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0.1 0.16" rpy="-0.558599 0 0"/>
      <geometry><cylinder radius="0.045" length="0.377359"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 -0.1 0.16" rpy="0.558599 0 0"/>
      <geometry><cylinder radius="0.045" length="0.377359"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.35" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.22"/>
    </inertial>
  </link>
  <joint name="l1" type="revolute">
    <parent link="chest"/>
    <child link="l_link1"/>
    <origin xyz="0 0.2 0.32" rpy="-1.570796 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="176" velocity="1.71"/>
  </joint>
  <link name="l_link1">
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
      <mass value="2"/>
      <inertia ixx="0.008467" ixy="0" ixz="0" iyy="0.008467" iyz="0" izz="0.0036"/>
    </inertial>
  </link>
  <joint name="l2" type="revolute">
    <parent link="l_link1"/>
    <child link="l_link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="176" velocity="1.71"/>
  </joint>
  <link name="l_link2">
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
      <mass value="2"/>
      <inertia ixx="0.008467" ixy="0" ixz="0" iyy="0.008467" iyz="0" izz="0.0036"/>
    </inertial>
  </link>
  <joint name="l3" type="revolute">
    <parent link="l_link2"/>
    <child link="l_link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="1.75"/>
  </joint>
  <link name="l_link3">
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
      <mass value="1.8"/>
      <inertia ixx="0.007361" ixy="0" ixz="0" iyy="0.007361" iyz="0" izz="0.002723"/>
    </inertial>
  </link>
  <joint name="l4" type="revolute">
    <parent link="l_link3"/>
    <child link="l_link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="100" velocity="2.27"/>
  </joint>
  <link name="l_link4">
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
      <mass value="1.8"/>
      <inertia ixx="0.007361" ixy="0" ixz="0" iyy="0.007361" iyz="0" izz="0.002723"/>
    </inertial>
  </link>
  <joint name="l5" type="revolute">
    <parent link="l_link4"/>
    <child link="l_link5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="2.44"/>
  </joint>
  <link name="l_link5">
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
      <mass value="1.3"/>
      <inertia ixx="0.004723" ixy="0" ixz="0" iyy="0.004723" iyz="0" izz="0.001625"/>
    </inertial>
  </link>
  <joint name="l6" type="revolute">
    <parent link="l_link5"/>
    <child link="l_link6"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="38" velocity="3.14"/>
  </joint>
  <link name="l_link6">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.01 0.01" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001247" ixy="0" ixz="0" iyy="0.001247" iyz="0" izz="0.001215"/>
    </inertial>
  </link>
  <joint name="l7" type="revolute">
    <parent link="l_link6"/>
    <child link="l_link7"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="38" velocity="3.14"/>
  </joint>
  <link name="l_link7">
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
      <mass value="0.5"/>
      <inertia ixx="0.000467" ixy="0" ixz="0" iyy="0.000467" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="l_tcp_joint" type="fixed">
    <parent link="l_link7"/>
    <child link="l_tcp"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
  </joint>
  <link name="l_tcp">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="fndgen_tool"/>
    </visual>
  </link>
  <joint name="l_hand_joint" type="fixed">
    <parent link="l_link7"/>
    <child link="l_hand"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
  </joint>
  <link name="l_hand">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0054" ixy="0" ixz="0" iyy="0.00702" iyz="0" izz="0.0027"/>
    </inertial>
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><box size="0.12 0.06 0.18"/></geometry>
      <material name="fndgen_tool"/>
    </visual>
  </link>
  <joint name="r1" type="revolute">
    <parent link="chest"/>
    <child link="r_link1"/>
    <origin xyz="0 -0.2 0.32" rpy="1.570796 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="176" velocity="1.71"/>
  </joint>
  <link name="r_link1">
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
      <mass value="2"/>
      <inertia ixx="0.008467" ixy="0" ixz="0" iyy="0.008467" iyz="0" izz="0.0036"/>
    </inertial>
  </link>
  <joint name="r2" type="revolute">
    <parent link="r_link1"/>
    <child link="r_link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="176" velocity="1.71"/>
  </joint>
  <link name="r_link2">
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
      <mass value="2"/>
      <inertia ixx="0.008467" ixy="0" ixz="0" iyy="0.008467" iyz="0" izz="0.0036"/>
    </inertial>
  </link>
  <joint name="r3" type="revolute">
    <parent link="r_link2"/>
    <child link="r_link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="1.75"/>
  </joint>
  <link name="r_link3">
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
      <mass value="1.8"/>
      <inertia ixx="0.007361" ixy="0" ixz="0" iyy="0.007361" iyz="0" izz="0.002723"/>
    </inertial>
  </link>
  <joint name="r4" type="revolute">
    <parent link="r_link3"/>
    <child link="r_link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="100" velocity="2.27"/>
  </joint>
  <link name="r_link4">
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
      <mass value="1.8"/>
      <inertia ixx="0.007361" ixy="0" ixz="0" iyy="0.007361" iyz="0" izz="0.002723"/>
    </inertial>
  </link>
  <joint name="r5" type="revolute">
    <parent link="r_link4"/>
    <child link="r_link5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="2.44"/>
  </joint>
  <link name="r_link5">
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
      <mass value="1.3"/>
      <inertia ixx="0.004723" ixy="0" ixz="0" iyy="0.004723" iyz="0" izz="0.001625"/>
    </inertial>
  </link>
  <joint name="r6" type="revolute">
    <parent link="r_link5"/>
    <child link="r_link6"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="38" velocity="3.14"/>
  </joint>
  <link name="r_link6">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.063" length="0.144"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.01 0.01" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001247" ixy="0" ixz="0" iyy="0.001247" iyz="0" izz="0.001215"/>
    </inertial>
  </link>
  <joint name="r7" type="revolute">
    <parent link="r_link6"/>
    <child link="r_link7"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="38" velocity="3.14"/>
  </joint>
  <link name="r_link7">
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
      <mass value="0.5"/>
      <inertia ixx="0.000467" ixy="0" ixz="0" iyy="0.000467" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="r_tcp_joint" type="fixed">
    <parent link="r_link7"/>
    <child link="r_tcp"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
  </joint>
  <link name="r_tcp">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="fndgen_tool"/>
    </visual>
  </link>
  <joint name="r_hand_joint" type="fixed">
    <parent link="r_link7"/>
    <child link="r_hand"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
  </joint>
  <link name="r_hand">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0054" ixy="0" ixz="0" iyy="0.00702" iyz="0" izz="0.0027"/>
    </inertial>
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><box size="0.12 0.06 0.18"/></geometry>
      <material name="fndgen_tool"/>
    </visual>
  </link>
</robot>
