<?xml version="1.0"?>
<package format="3">
  <name>acme_gripper_description</name>
  <version>1.0.0</version>
  <description>A parallel gripper for the acme arm.</description>
  <maintainer email="test@example.com">cartesian_lq tests</maintainer>
  <license>BSD-3-Clause</license>
</package>
