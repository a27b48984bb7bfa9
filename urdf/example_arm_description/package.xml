<?xml version="1.0"?>
<package format="3">
  <name>example_arm_description</name>
  <version>0.1.0</version>
  <description>A small six-joint arm with a two-finger gripper, in the layout of a ROS description package, for the documentation's examples.</description>
  <maintainer email="maintainers@example.com">the cartesian_lq authors</maintainer>
  <license>BSD-3-Clause</license>
</package>
