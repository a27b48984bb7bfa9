<?xml version="1.0"?>
<!--
  macro_mini_spatial: the seed paper's idea (a large slow arm carrying a small fast one) in 3-D.

  Large ("macro") arm, 3 DoF:
    macro_yaw      about z at the base (z = 0), turns macro_column: a 0.2 x 0.2 x 0.3 m box, 10 kg;
    macro_shoulder about y at the top of the column (z = 0.3 m), link macro_link1: 1 m along x, 20 kg;
    macro_elbow    about y at (1, 0, 0) of macro_link1, link macro_link2: 1 m along x, 20 kg.
    Links are 1.0 x 0.1 x 0.1 m boxes.
  Fixed frame mini_base at (1, 0, 0) of macro_link2 (its end), axes of macro_link2.
  Small ("mini") positioner, 3 DoF, yaw-pitch-pitch:
    mini_1 about z at mini_base, link mini_link1: 0.1 m along x, 1 kg;
    mini_2 about y at (0.1, 0, 0) of mini_link1, link mini_link2: 0.1 m along x, 1 kg;
    mini_3 about y at (0.1, 0, 0) of mini_link2, link mini_link3: 0.1 m along x, 1 kg.
    Links are 0.1 x 0.03 x 0.03 m boxes.
  Fixed frame tip at (0.1, 0, 0) of mini_link3. base_link is massless (fixed to the world).
  Total moving mass: 10 + 20 + 20 + 3 x 1 = 53 kg.

  Inertias: homogeneous boxes, exact. A box of mass m and side lengths a (x), b (y), c (z),
  about its centre of mass (the box centre, at (a/2, 0, 0) for the beams, (0, 0, c/2) for the column):
    ixx = m (b^2 + c^2) / 12,  iyy = m (a^2 + c^2) / 12,  izz = m (a^2 + b^2) / 12,  products 0.

  Limits (project choice):
    effort   : 3000 N m on the macro joints (gravity needs a few hundred), 100 N m on mini joints;
    velocity : 2 rad/s on the macro joints (slow), 10 rad/s on the mini joints (fast);
    position : macro_yaw +-pi, macro_shoulder +-2.0, macro_elbow +-2.6, mini_* +-2.6 rad.
  No damping or friction.

  NOMINAL configuration (rad; order macro_yaw, macro_shoulder, macro_elbow, mini_1, mini_2, mini_3):
    q_nominal = [0 -0.7853981633974483 1.5707963267948966 0 -1.0471975511965976 2.0943951023931953]
    = (0, -45, 90, 0, -60, 120) deg: upper arm 45 deg up, forearm 45 deg down, tip in front of
    the base (x > 0); the mini positioner is bent into a triangle whose tip lies 0.2 m along
    the x axis of mini_base. At q_nominal the 3x6 position
    Jacobian of tip and the 3x3 Jacobian of (tip - mini_base) w.r.t. the mini joints are both
    well conditioned: cond = 2.85 and 2.83 (see tests/test_macro_mini_spatial.py).
  Visual: coloured boxes, large links blue, small links orange; no meshes.
-->
<robot name="macro_mini_spatial">
  <material name="large"><color rgba="0.20 0.35 0.80 1.0"/></material>
  <material name="small"><color rgba="0.95 0.55 0.10 1.0"/></material>
  <material name="base"><color rgba="0.30 0.30 0.30 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="0.05"/></geometry>
      <material name="base"/>
    </visual>
  </link>

  <joint name="macro_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="macro_column"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="3000" velocity="2"/>
  </joint>
  <link name="macro_column">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.108333333333" ixy="0" ixz="0" iyy="0.108333333333" iyz="0" izz="0.0666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.3"/></geometry>
      <material name="large"/>
    </visual>
  </link>

  <joint name="macro_shoulder" type="revolute">
    <parent link="macro_column"/>
    <child link="macro_link1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="3000" velocity="2"/>
  </joint>
  <link name="macro_link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.0333333333333" ixy="0" ixz="0" iyy="1.68333333333" iyz="0" izz="1.68333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1 0.1 0.1"/></geometry>
      <material name="large"/>
    </visual>
  </link>

  <joint name="macro_elbow" type="revolute">
    <parent link="macro_link1"/>
    <child link="macro_link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="3000" velocity="2"/>
  </joint>
  <link name="macro_link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.0333333333333" ixy="0" ixz="0" iyy="1.68333333333" iyz="0" izz="1.68333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1 0.1 0.1"/></geometry>
      <material name="large"/>
    </visual>
  </link>

  <joint name="mini_base_joint" type="fixed">
    <parent link="macro_link2"/>
    <child link="mini_base"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="mini_base"/>

  <joint name="mini_1" type="revolute">
    <parent link="mini_base"/>
    <child link="mini_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="100" velocity="10"/>
  </joint>
  <link name="mini_link1">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.000908333333333" iyz="0" izz="0.000908333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.03 0.03"/></geometry>
      <material name="small"/>
    </visual>
  </link>

  <joint name="mini_2" type="revolute">
    <parent link="mini_link1"/>
    <child link="mini_link2"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="100" velocity="10"/>
  </joint>
  <link name="mini_link2">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.000908333333333" iyz="0" izz="0.000908333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.03 0.03"/></geometry>
      <material name="small"/>
    </visual>
  </link>

  <joint name="mini_3" type="revolute">
    <parent link="mini_link2"/>
    <child link="mini_link3"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="100" velocity="10"/>
  </joint>
  <link name="mini_link3">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.000908333333333" iyz="0" izz="0.000908333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.03 0.03"/></geometry>
      <material name="small"/>
    </visual>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="mini_link3"/>
    <child link="tip"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
