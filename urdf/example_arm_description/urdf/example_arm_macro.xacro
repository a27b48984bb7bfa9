<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="params" value="${xacro.load_yaml('$(find example_arm_description)/config/joints.yaml')}"/>

  <xacro:macro name="inertial_of" params="link">
    <xacro:property name="p" value="${params[link]}"/>
    <xacro:property name="i" value="${p['inertia'].split()}"/>
    <inertial>
      <origin xyz="${p['com']}" rpy="0 0 0"/>
      <mass value="${p['mass']}"/>
      <inertia ixx="${i[0]}" iyy="${i[1]}" izz="${i[2]}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </xacro:macro>

  <xacro:macro name="segment" params="prefix joint parent child">
    <xacro:property name="j" value="${params[joint]}"/>
    <joint name="${prefix}${joint}" type="revolute">
      <parent link="${prefix}${parent}"/>
      <child link="${prefix}${child}"/>
      <origin xyz="${j['xyz']}" rpy="0 0 0"/>
      <axis xyz="${j['axis']}"/>
      <limit lower="${j['lower']}" upper="${j['upper']}" effort="${j['effort']}" velocity="${j['velocity']}"/>
      <dynamics damping="${j['damping']}"/>
    </joint>
    <link name="${prefix}${child}">
      <xacro:inertial_of link="${child}"/>
    </link>
  </xacro:macro>

  <xacro:macro name="example_arm" params="prefix">
    <link name="${prefix}base_link"/>
    <xacro:segment prefix="${prefix}" joint="joint_1" parent="base_link" child="link_1"/>
    <xacro:segment prefix="${prefix}" joint="joint_2" parent="link_1" child="link_2"/>
    <xacro:segment prefix="${prefix}" joint="joint_3" parent="link_2" child="link_3"/>
    <xacro:segment prefix="${prefix}" joint="joint_4" parent="link_3" child="link_4"/>
    <xacro:segment prefix="${prefix}" joint="joint_5" parent="link_4" child="link_5"/>
    <xacro:segment prefix="${prefix}" joint="joint_6" parent="link_5" child="link_6"/>
    <!-- The mounting flange (ROS-Industrial's tool0). -->
    <joint name="${prefix}flange" type="fixed">
      <parent link="${prefix}link_6"/>
      <child link="${prefix}tool0"/>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
    </joint>
    <link name="${prefix}tool0"/>
  </xacro:macro>

  <!-- A two-finger gripper on the flange: the right finger mimics the left. -->
  <xacro:macro name="gripper" params="prefix">
    <joint name="${prefix}hand_mount" type="fixed">
      <parent link="${prefix}tool0"/>
      <child link="${prefix}hand"/>
    </joint>
    <link name="${prefix}hand">
      <inertial>
        <origin xyz="0 0 0.03" rpy="0 0 0"/>
        <mass value="0.5"/>
        <inertia ixx="0.0005" iyy="0.0005" izz="0.0003" ixy="0" ixz="0" iyz="0"/>
      </inertial>
    </link>
    <xacro:macro name="finger" params="side sign mimic">
      <joint name="${prefix}${side}_finger_joint" type="prismatic">
        <parent link="${prefix}hand"/>
        <child link="${prefix}${side}_finger"/>
        <origin xyz="0 0 0.06" rpy="0 0 0"/>
        <axis xyz="0 ${sign} 0"/>
        <limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
        <xacro:if value="${mimic}"><mimic joint="${prefix}left_finger_joint"/></xacro:if>
      </joint>
      <link name="${prefix}${side}_finger">
        <inertial>
          <origin xyz="0 0 0.02" rpy="0 0 0"/>
          <mass value="0.05"/>
          <inertia ixx="0.00001" iyy="0.00001" izz="0.00001" ixy="0" ixz="0" iyz="0"/>
        </inertial>
      </link>
    </xacro:macro>
    <xacro:finger side="left" sign="1" mimic="false"/>
    <xacro:finger side="right" sign="-1" mimic="true"/>
  </xacro:macro>
</robot>
