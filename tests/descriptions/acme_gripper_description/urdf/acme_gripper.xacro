<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- A parallel gripper: two prismatic fingers, the right one mimicking the left. -->
  <xacro:macro name="acme_gripper" params="prefix parent *origin">
    <joint name="${prefix}gripper_mount" type="fixed">
      <parent link="${parent}"/>
      <child link="${prefix}gripper_base"/>
      <xacro:insert_block name="origin"/>
    </joint>
    <link name="${prefix}gripper_base">
      <inertial>
        <origin xyz="0 0 0.03"/><mass value="0.5"/>
        <inertia ixx="4e-4" iyy="4e-4" izz="3e-4" ixy="0" ixz="0" iyz="0"/>
      </inertial>
    </link>
    <xacro:macro name="finger" params="side sign mimic:=false">
      <link name="${prefix}${side}_finger">
        <inertial>
          <origin xyz="0 0 0.02"/><mass value="0.05"/>
          <inertia ixx="1e-5" iyy="1e-5" izz="5e-6" ixy="0" ixz="0" iyz="0"/>
        </inertial>
      </link>
      <joint name="${prefix}${side}_finger_joint" type="prismatic">
        <parent link="${prefix}gripper_base"/>
        <child link="${prefix}${side}_finger"/>
        <origin xyz="0 0 0.06"/>
        <axis xyz="0 ${sign} 0"/>
        <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
        <xacro:if value="${mimic}">
          <mimic joint="${prefix}left_finger_joint" multiplier="1" offset="0"/>
        </xacro:if>
      </joint>
    </xacro:macro>
    <xacro:finger side="left" sign="1"/>
    <xacro:finger side="right" sign="-1" mimic="true"/>
    <link name="${prefix}gripper_tcp"/>
    <joint name="${prefix}gripper_tcp_joint" type="fixed">
      <parent link="${prefix}gripper_base"/>
      <child link="${prefix}gripper_tcp"/>
      <origin xyz="0 0 0.12"/>
    </joint>
  </xacro:macro>
</robot>
