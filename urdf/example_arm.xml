<mujoco model="example_arm">
  <!-- The arm of example_arm_description/ in MJCF, as MuJoCo Menagerie writes its arms:
       default classes for the drive, a site where a tool attaches, a two-finger hand
       whose fingers an equality couples. No meshes: every geom is a primitive. -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="example_arm">
      <joint armature="0.01" damping="0.5" frictionloss="0.05" actuatorfrcrange="-40 40"/>
      <geom type="capsule" size="0.03" contype="0" conaffinity="0" group="2"/>
      <default class="wrist">
        <joint armature="0.002" damping="0.1" actuatorfrcrange="-10 10"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.04" armature="0" damping="0" frictionloss="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base_link" childclass="example_arm">
      <body name="link_1" pos="0 0 0.1">
        <inertial pos="0 0 0.05" mass="2.0" diaginertia="0.006 0.006 0.004"/>
        <joint name="joint_1" axis="0 0 1" range="-2.9 2.9"/>
        <body name="link_2" pos="0 0 0.1">
          <inertial pos="0 0 0.15" mass="1.5" diaginertia="0.012 0.012 0.002"/>
          <joint name="joint_2" axis="0 1 0" range="-2.0 2.0"/>
          <geom fromto="0 0 0 0 0 0.3"/>
          <body name="link_3" pos="0 0 0.3">
            <inertial pos="0 0 0.12" mass="1.0" diaginertia="0.006 0.006 0.001"/>
            <joint name="joint_3" axis="0 1 0" range="-0.2 2.6"/>
            <geom fromto="0 0 0 0 0 0.25"/>
            <body name="link_4" pos="0 0 0.25">
              <inertial pos="0 0 0.02" mass="0.4" diaginertia="0.0004 0.0004 0.0003"/>
              <joint name="joint_4" axis="0 0 1" range="-2.9 2.9" class="wrist"/>
              <body name="link_5" pos="0 0 0.05">
                <inertial pos="0 0 0.02" mass="0.3" diaginertia="0.0003 0.0003 0.0002"/>
                <joint name="joint_5" axis="0 1 0" range="-2.0 2.0" class="wrist"/>
                <body name="link_6" pos="0 0 0.05">
                  <inertial pos="0 0 0.01" mass="0.2" diaginertia="0.0001 0.0001 0.0001"/>
                  <joint name="joint_6" axis="0 0 1" range="-2.9 2.9" class="wrist"/>
                  <site name="attachment_site" pos="0 0 0.03"/>
                  <body name="hand" pos="0 0 0.03">
                    <inertial pos="0 0 0.03" mass="0.5" diaginertia="0.0005 0.0005 0.0003"/>
                    <body name="left_finger" pos="0 0 0.06">
                      <inertial pos="0 0 0.02" mass="0.05" diaginertia="0.00001 0.00001 0.00001"/>
                      <joint name="left_finger_joint" class="finger" axis="0 1 0"/>
                    </body>
                    <body name="right_finger" pos="0 0 0.06">
                      <inertial pos="0 0 0.02" mass="0.05" diaginertia="0.00001 0.00001 0.00001"/>
                      <joint name="right_finger_joint" class="finger" axis="0 -1 0"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <joint joint1="left_finger_joint" joint2="right_finger_joint"/>
  </equality>
</mujoco>
