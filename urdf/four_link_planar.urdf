<?xml version="1.0"?>
<!--
  Four-link planar arm of the seed paper, section 4 (eq. 18-19).
  All joint axes are along z: the arm moves in the horizontal plane, gravity has no effect.
  Links are homogeneous thin beams along their own x axis:
    l1 = l2 = 1 m, m1 = m2 = 20 kg; l3 = l4 = 0.1 m, m3 = m4 = 1 kg.
  Inertial: centre of mass at (l/2, 0, 0); inertia about the COM
    izz = iyy = m l^2 / 12  (thin rod),
    ixx = 1e-6 m l^2        (project choice: a tiny positive value so that the inertia is
                             physically valid; it does not enter the planar dynamics).
  Joint i+1 sits at (l_i, 0, 0) of link i. Fixed frames (massless links):
    link2_end : end of link 2 = base of the small manipulator (same origin as joint3),
    hand      : end of link 4.
  Limits (the paper gives none; these are the project's choice):
    position : [-pi, pi] on every joint (q = (30, -60, 75, -90) deg is well inside),
    effort   : 2000 N m on joint1, joint2; 200 N m on joint3, joint4,
    velocity : 10 rad/s on every joint.
  No <dynamics> damping or friction: the paper has V = 0.
  Visual: boxes sized to the links (large links blue, small links orange); no meshes.
-->
<robot name="four_link_planar">
  <material name="large"><color rgba="0.20 0.35 0.80 1.0"/></material>
  <material name="small"><color rgba="0.95 0.55 0.10 1.0"/></material>
  <material name="base"><color rgba="0.30 0.30 0.30 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.04"/></geometry>
      <material name="base"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="2000" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="1.6666666666666667" iyz="0" izz="1.6666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.08 0.08"/></geometry>
      <material name="large"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="2000" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="1.6666666666666667" iyz="0" izz="1.6666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.08 0.08"/></geometry>
      <material name="large"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="200" velocity="10"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="0.0008333333333333335" iyz="0" izz="0.0008333333333333335"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.02 0.02"/></geometry>
      <material name="small"/>
    </visual>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="200" velocity="10"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-08" ixy="0" ixz="0" iyy="0.0008333333333333335" iyz="0" izz="0.0008333333333333335"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.02 0.02"/></geometry>
      <material name="small"/>
    </visual>
  </link>

  <joint name="link2_end_joint" type="fixed">
    <parent link="link2"/>
    <child link="link2_end"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="link2_end"/>

  <joint name="hand_joint" type="fixed">
    <parent link="link4"/>
    <child link="hand"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hand"/>
</robot>
