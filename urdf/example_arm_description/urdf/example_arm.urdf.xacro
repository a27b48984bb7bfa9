<?xml version="1.0"?>
<robot name="example_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="gripper" default="true"/>

  <xacro:include filename="$(find example_arm_description)/urdf/example_arm_macro.xacro"/>
  <xacro:example_arm prefix="$(arg prefix)"/>
  <xacro:if value="$(arg gripper)">
    <xacro:gripper prefix="$(arg prefix)"/>
  </xacro:if>
</robot>
