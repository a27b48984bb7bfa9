<?xml version="1.0"?>
<robot name="acme_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="arm_type" default="acme6"/>
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="gripper" default="false"/>

  <xacro:include filename="$(find acme_arm_description)/urdf/acme_arm_macro.xacro"/>
  <xacro:acme_arm prefix="$(arg prefix)" arm_type="$(arg arm_type)"/>

  <xacro:if value="$(arg gripper)">
    <xacro:include filename="$(find acme_gripper_description)/urdf/acme_gripper.xacro"/>
    <xacro:acme_gripper prefix="$(arg prefix)" parent="$(arg prefix)tool0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </xacro:acme_gripper>
  </xacro:if>
</robot>
