<?xml version="1.0"?>
<robot name="planar6">
  <!-- Planar 6-DOF manipulator (paper Fig. 4). World: X horizontal, Y up, gravity along -Y. -->
  <material name="fndgen_link"><color rgba="0.55 0.62 0.72 1"/></material>
  <material name="fndgen_joint"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="fndgen_tool"><color rgba="0.85 0.15 0.15 1"/></material>
  <material name="fndgen_base"><color rgba="0.3 0.3 0.3 1"/></material>
  <link name="world">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 -0.0375 0" rpy="0 0 0"/>
      <geometry><box size="2.4 0.025 0.025"/></geometry>
      <material name="fndgen_base"/>
    </visual>
  </link>
  <joint name="j1" type="prismatic">
    <parent link="world"/>
    <child link="cart"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.0" effort="500" velocity="2"/>
  </joint>
  <link name="cart">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0.125 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.25"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.075 0.075"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="cart"/>
    <child link="link2"/>
    <origin xyz="0 0.25 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="500" velocity="5"/>
  </joint>
  <link name="link2">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0.25 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.25 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="500" velocity="5"/>
  </joint>
  <link name="link3">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0.25 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.25 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="500" velocity="5"/>
  </joint>
  <link name="link4">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0.25 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.25 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="500" velocity="5"/>
  </joint>
  <link name="link5">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0.25 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.25 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="500" velocity="5"/>
  </joint>
  <link name="link6">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0.25 0" rpy="-1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="fndgen_link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="fndgen_joint"/>
    </visual>
    <inertial>
      <origin xyz="0 0.25 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="link6"/>
    <child link="tcp"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
  </joint>
  <link name="tcp">
    <!-- visual only: no effect on the dynamics -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="fndgen_tool"/>
    </visual>
  </link>
</robot>
