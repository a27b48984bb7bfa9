<mujoco model="acme7">
  <!-- A Menagerie-style seven-joint arm with a two-finger hand (mesh files not shipped). -->
  <compiler angle="radian" meshdir="assets" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="acme7">
      <joint armature="0.1" damping="1" frictionloss="0.1"/>
      <general dyntype="none" biastype="affine" ctrlrange="-2.9 2.9" forcerange="-87 87"/>
      <default class="wrist">
        <joint armature="0.03" damping="0.4"/>
        <general forcerange="-12 12"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.04" armature="0" damping="0" frictionloss="0"/>
      </default>
      <default class="visual"><geom type="mesh" contype="0" conaffinity="0" group="2"/></default>
    </default>
  </default>

  <asset>
    <mesh name="link0" file="link0.obj"/>
    <mesh name="link1" file="link1.obj"/>
    <mesh name="hand" file="hand.obj"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="acme7">
      <inertial pos="-0.04 0 0.06" mass="3.0" diaginertia="0.012 0.015 0.012"/>
      <geom mesh="link0" class="visual"/>
      <body name="link1" pos="0 0 0.333">
        <inertial pos="0 -0.03 -0.07" mass="4.97" diaginertia="0.70 0.70 0.009"/>
        <joint name="joint1" axis="0 0 1" range="-2.9 2.9"/>
        <geom mesh="link1" class="visual"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial pos="-0.004 -0.03 0.03" mass="0.65" diaginertia="0.008 0.028 0.026"/>
          <joint name="joint2" axis="0 0 1" range="-1.76 1.76"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <inertial pos="0.03 0.04 -0.07" mass="3.23" diaginertia="0.037 0.036 0.011"/>
            <joint name="joint3" axis="0 0 1" range="-2.9 2.9"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial pos="-0.05 0.1 0.03" mass="3.59" diaginertia="0.026 0.018 0.029"/>
              <joint name="joint4" axis="0 0 1" range="-3.07 -0.07"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial pos="-0.01 0.04 -0.1" mass="1.23" diaginertia="0.036 0.029 0.009"/>
                <joint name="joint5" axis="0 0 1" range="-2.9 2.9" class="wrist"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial pos="0.06 -0.01 0.01" mass="1.67" diaginertia="0.002 0.004 0.005"/>
                  <joint name="joint6" axis="0 0 1" range="-0.02 3.75" class="wrist"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial pos="0.01 0.01 0.08" mass="0.74" diaginertia="0.012 0.010 0.005"/>
                    <joint name="joint7" axis="0 0 1" range="-2.9 2.9" class="wrist"/>
                    <site name="attachment_site" pos="0 0 0.107"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.001 0.0025 0.0017"/>
                      <geom mesh="hand" class="visual"/>
                      <site name="camera_mount" pos="0.05 0 0.02"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial pos="0 0 0" mass="0.015" diaginertia="2.4e-06 2.3e-06 7.6e-07"/>
                        <joint name="finger_joint1" class="finger" axis="0 1 0"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <inertial pos="0 0 0" mass="0.015" diaginertia="2.4e-06 2.3e-06 7.6e-07"/>
                        <joint name="finger_joint2" class="finger" axis="0 1 0"/>
                      </body>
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

  <tendon>
    <fixed name="split">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_joint1" joint2="finger_joint2" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <actuator>
    <general class="acme7" name="actuator1" joint="joint1" gainprm="4500" biasprm="0 -4500 -450"/>
    <general class="acme7" name="actuator2" joint="joint2" gainprm="4500" biasprm="0 -4500 -450" ctrlrange="-1.76 1.76"/>
    <general class="acme7" name="actuator3" joint="joint3" gainprm="3500" biasprm="0 -3500 -350"/>
    <general class="acme7" name="actuator4" joint="joint4" gainprm="3500" biasprm="0 -3500 -350" ctrlrange="-3.07 -0.07"/>
    <motor class="acme7" name="actuator5" joint="joint5" gear="6" ctrlrange="-2 2" forcelimited="false"/>
    <general class="wrist" name="actuator6" joint="joint6" gainprm="2000" biasprm="0 -2000 -200" ctrlrange="-0.02 3.75"/>
    <general class="wrist" name="actuator7" joint="joint7" gainprm="2000" biasprm="0 -2000 -200"/>
    <general class="acme7" name="actuator8" tendon="split" forcerange="-100 100" ctrlrange="0 255"
             gainprm="0.01568627451 0 0" biasprm="0 -100 -10"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0 -1.57079 0 1.57079 -0.7853 0.04 0.04"/>
  </keyframe>
</mujoco>
