<?xml version="1.0"?>
<package format="3">
  <name>acme_arm_description</name>
  <version>1.0.0</version>
  <description>A vendor-style xacro description of the generic six-joint test arm.</description>
  <maintainer email="test@example.com">cartesian_lq tests</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>acme_gripper_description</exec_depend>
</package>
