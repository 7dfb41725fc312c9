<?xml version="1.0"?>
<!-- A small fixed-base robot with two 2-DoF arms, for tests/test_bad_inputs.py: each arm is a yaw
     (z) joint on the body and a pitch (y) joint, links 0.3 m long along z, with a fixed TCP link. -->
<robot name="two_arm">
  <link name="body">
    <inertial><origin xyz="0 0 0.25"/><mass value="5"/><inertia ixx="0.12" iyy="0.12" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="l_upper">
    <inertial><origin xyz="0 0 0.15"/><mass value="1"/><inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="l_fore">
    <inertial><origin xyz="0 0 0.15"/><mass value="1"/><inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="l_tcp"/>
  <link name="r_upper">
    <inertial><origin xyz="0 0 0.15"/><mass value="1"/><inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="r_fore">
    <inertial><origin xyz="0 0 0.15"/><mass value="1"/><inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="r_tcp"/>
  <joint name="l1" type="revolute">
    <parent link="body"/><child link="l_upper"/><origin xyz="0 0.25 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="l2" type="revolute">
    <parent link="l_upper"/><child link="l_fore"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="l_tcp_joint" type="fixed">
    <parent link="l_fore"/><child link="l_tcp"/><origin xyz="0 0 0.3"/>
  </joint>
  <joint name="r1" type="revolute">
    <parent link="body"/><child link="r_upper"/><origin xyz="0 -0.25 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="r2" type="revolute">
    <parent link="r_upper"/><child link="r_fore"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>
  </joint>
  <joint name="r_tcp_joint" type="fixed">
    <parent link="r_fore"/><child link="r_tcp"/><origin xyz="0 0 0.3"/>
  </joint>
</robot>
