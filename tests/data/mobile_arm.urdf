<?xml version="1.0"?>
<!-- A small test robot for the State's parity with pinocchio: a planar mobile base (added in the
     test as pinocchio's JointModelPlanar root joint), a prismatic lift, a continuous shoulder yaw
     (nq = 2), two revolute joints, a mimic joint and two TCP frames. -->
<robot name="mobile_arm">
  <link name="base">
    <inertial><origin xyz="0 0 0.1"/><mass value="20"/><inertia ixx="0.8" iyy="0.9" izz="1.2" ixy="0.01" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="mast">
    <inertial><origin xyz="0 0 0.3"/><mass value="4"/><inertia ixx="0.12" iyy="0.12" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="shoulder">
    <inertial><origin xyz="0.02 0 0.05"/><mass value="2"/><inertia ixx="0.01" iyy="0.012" izz="0.008" ixy="0" ixz="0.001" iyz="0"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0.15 0 0"/><mass value="2.5"/><inertia ixx="0.005" iyy="0.03" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0.12 0.01 0"/><mass value="1.5"/><inertia ixx="0.003" iyy="0.02" izz="0.02" ixy="0.001" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="finger">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tcp"/>
  <link name="side_tcp"/>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="mast"/><origin xyz="0.1 0.05 0.3"/><axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.5" effort="200" velocity="0.5"/>
  </joint>
  <joint name="yaw" type="continuous">
    <parent link="mast"/><child link="shoulder"/><origin xyz="0 0 0.6" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit effort="50" velocity="2.0"/>
  </joint>
  <joint name="pitch" type="revolute">
    <parent link="shoulder"/><child link="upper"/><origin xyz="0.05 0 0.08" rpy="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="2.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0.3 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="2.5"/>
  </joint>
  <joint name="finger_joint" type="revolute">
    <parent link="fore"/><child link="finger"/><origin xyz="0.25 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.0" effort="5" velocity="3.0"/>
    <mimic joint="elbow" multiplier="-0.5" offset="0.1"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <parent link="finger"/><child link="tcp"/><origin xyz="0.05 0 0" rpy="0.1 0.2 0.3"/>
  </joint>
  <joint name="side_joint" type="fixed">
    <parent link="shoulder"/><child link="side_tcp"/><origin xyz="0 0.1 0.05"/>
  </joint>
</robot>
