<?xml version="1.0"?>
<!-- Justin-like upper body, written by robots/justin/build_urdf.py from the figures in
     DESIGN.md. torso_4 is passive: the controller couples it as q4 = -(q2 + q3)
     (robot.toml, [coupling]); URDF mimic joints can follow only one joint. -->
<robot name="justin">
  <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.34695"/>
      <mass value="30"/>
      <inertia ixx="1.37249" ixy="0" ixz="0" iyy="1.37249" iyz="0" izz="0.3375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.34695"/>
      <geometry><cylinder radius="0.15" length="0.6939"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="torso_1" type="revolute">
    <parent link="base_link"/>
    <child link="torso_1_link"/>
    <origin xyz="0 0 0.6939" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="300.0" velocity="1.5"/>
  </joint>
  <link name="torso_1_link">
    <inertial>
      <origin xyz="0 0 0.04"/>
      <mass value="4"/>
      <inertia ixx="0.0165333" ixy="0" ixz="0" iyy="0.0165333" iyz="0" izz="0.0288"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04"/>
      <geometry><cylinder radius="0.12" length="0.08"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="torso_2" type="revolute">
    <parent link="torso_1_link"/>
    <child link="torso_2_link"/>
    <origin xyz="0 0 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="1.57" effort="300.0" velocity="1.5"/>
  </joint>
  <link name="torso_2_link">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="8"/>
      <inertia ixx="0.0842" ixy="0" ixz="0" iyy="0.0842" iyz="0" izz="0.0484"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.11" length="0.3"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="torso_3" type="revolute">
    <parent link="torso_2_link"/>
    <child link="torso_3_link"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09" upper="0.5" effort="300.0" velocity="1.5"/>
  </joint>
  <link name="torso_3_link">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="8"/>
      <inertia ixx="0.0842" ixy="0" ixz="0" iyy="0.0842" iyz="0" izz="0.0484"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.11" length="0.3"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="torso_4" type="revolute">
    <parent link="torso_3_link"/>
    <child link="torso_4_link"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="300.0" velocity="1.5"/>
  </joint>
  <link name="torso_4_link">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="12"/>
      <inertia ixx="0.1575" ixy="0" ixz="0" iyy="0.1575" iyz="0" izz="0.135"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.15" length="0.3"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_arm_1" type="revolute">
    <parent link="torso_4_link"/>
    <child link="left_arm_link1"/>
    <origin xyz="0.088 0.256 0.19" rpy="-2.09439510239 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="176.0" velocity="1.92"/>
  </joint>
  <link name="left_arm_link1">
    <inertial>
      <origin xyz="0 0 0.06"/>
      <mass value="2.7"/>
      <inertia ixx="0.0065475" ixy="0" ixz="0" iyy="0.0065475" iyz="0" izz="0.006615"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06"/>
      <geometry><cylinder radius="0.07" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_arm_2" type="revolute">
    <parent link="left_arm_link1"/>
    <child link="left_arm_link2"/>
    <origin xyz="0 0 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="176.0" velocity="1.92"/>
  </joint>
  <link name="left_arm_link2">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.7"/>
      <inertia ixx="0.0118519" ixy="0" ixz="0" iyy="0.0118519" iyz="0" izz="0.00570375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <joint name="left_arm_3" type="revolute">
    <parent link="left_arm_link2"/>
    <child link="left_arm_link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="100.0" velocity="2.23"/>
  </joint>
  <link name="left_arm_link3">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.010974" ixy="0" ixz="0" iyy="0.010974" iyz="0" izz="0.00528125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_arm_4" type="revolute">
    <parent link="left_arm_link3"/>
    <child link="left_arm_link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="100.0" velocity="2.23"/>
  </joint>
  <link name="left_arm_link4">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.0105833" ixy="0" ixz="0" iyy="0.0105833" iyz="0" izz="0.0045"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <joint name="left_arm_5" type="revolute">
    <parent link="left_arm_link4"/>
    <child link="left_arm_link5"/>
    <origin xyz="0 0 0.195" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="100.0" velocity="3.56"/>
  </joint>
  <link name="left_arm_link5">
    <inertial>
      <origin xyz="0 0 0.095"/>
      <mass value="1.7"/>
      <inertia ixx="0.00664417" ixy="0" ixz="0" iyy="0.00664417" iyz="0" izz="0.00306"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.095"/>
      <geometry><cylinder radius="0.06" length="0.19"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_arm_6" type="revolute">
    <parent link="left_arm_link5"/>
    <child link="left_arm_link6"/>
    <origin xyz="0 0 0.195" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.785" upper="1.396" effort="38.0" velocity="3.21"/>
  </joint>
  <link name="left_arm_link6">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="1.6"/>
      <inertia ixx="0.00169" ixy="0" ixz="0" iyy="0.00169" iyz="0" izz="0.00242"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><cylinder radius="0.055" length="0.06"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <joint name="left_arm_7" type="revolute">
    <parent link="left_arm_link6"/>
    <child link="left_arm_link7"/>
    <origin xyz="0 0 0.0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785" upper="2.356" effort="38.0" velocity="3.21"/>
  </joint>
  <link name="left_arm_link7">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004375" ixy="0" ixz="0" iyy="0.0004375" iyz="0" izz="0.000375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_tcp_joint" type="fixed">
    <parent link="left_arm_link7"/>
    <child link="left_tcp"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="left_tcp"/>
  <joint name="right_arm_1" type="revolute">
    <parent link="torso_4_link"/>
    <child link="right_arm_link1"/>
    <origin xyz="0.088 -0.256 0.19" rpy="2.09439510239 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="176.0" velocity="1.92"/>
  </joint>
  <link name="right_arm_link1">
    <inertial>
      <origin xyz="0 0 0.06"/>
      <mass value="2.7"/>
      <inertia ixx="0.0065475" ixy="0" ixz="0" iyy="0.0065475" iyz="0" izz="0.006615"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06"/>
      <geometry><cylinder radius="0.07" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_arm_2" type="revolute">
    <parent link="right_arm_link1"/>
    <child link="right_arm_link2"/>
    <origin xyz="0 0 0.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="176.0" velocity="1.92"/>
  </joint>
  <link name="right_arm_link2">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.7"/>
      <inertia ixx="0.0118519" ixy="0" ixz="0" iyy="0.0118519" iyz="0" izz="0.00570375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <joint name="right_arm_3" type="revolute">
    <parent link="right_arm_link2"/>
    <child link="right_arm_link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="100.0" velocity="2.23"/>
  </joint>
  <link name="right_arm_link3">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.010974" ixy="0" ixz="0" iyy="0.010974" iyz="0" izz="0.00528125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.065" length="0.2"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_arm_4" type="revolute">
    <parent link="right_arm_link3"/>
    <child link="right_arm_link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094" upper="2.094" effort="100.0" velocity="2.23"/>
  </joint>
  <link name="right_arm_link4">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="2.5"/>
      <inertia ixx="0.0105833" ixy="0" ixz="0" iyy="0.0105833" iyz="0" izz="0.0045"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <joint name="right_arm_5" type="revolute">
    <parent link="right_arm_link4"/>
    <child link="right_arm_link5"/>
    <origin xyz="0 0 0.195" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="100.0" velocity="3.56"/>
  </joint>
  <link name="right_arm_link5">
    <inertial>
      <origin xyz="0 0 0.095"/>
      <mass value="1.7"/>
      <inertia ixx="0.00664417" ixy="0" ixz="0" iyy="0.00664417" iyz="0" izz="0.00306"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.095"/>
      <geometry><cylinder radius="0.06" length="0.19"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_arm_6" type="revolute">
    <parent link="right_arm_link5"/>
    <child link="right_arm_link6"/>
    <origin xyz="0 0 0.195" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.785" upper="1.396" effort="38.0" velocity="3.21"/>
  </joint>
  <link name="right_arm_link6">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="1.6"/>
      <inertia ixx="0.00169" ixy="0" ixz="0" iyy="0.00169" iyz="0" izz="0.00242"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><cylinder radius="0.055" length="0.06"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <joint name="right_arm_7" type="revolute">
    <parent link="right_arm_link6"/>
    <child link="right_arm_link7"/>
    <origin xyz="0 0 0.0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785" upper="2.356" effort="38.0" velocity="3.21"/>
  </joint>
  <link name="right_arm_link7">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004375" ixy="0" ixz="0" iyy="0.0004375" iyz="0" izz="0.000375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_tcp_joint" type="fixed">
    <parent link="right_arm_link7"/>
    <child link="right_tcp"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="right_tcp"/>
</robot>
