<!--
  PR2 (Willow Garage) for lfd-env: torso, head with Kinect, two 7-DOF arms, parallel grippers.
  Minimum MuJoCo version: 4.0.1.

  Derived from the public pr2_description URDF/xacro figures (docs/robot.md):
    1. Kinematic chain: joint names, origins, axes and limits exactly as the datasheet (docs/robot.md).
    2. Masses from the datasheet; inertias are rough boxes around each link (untuned).
    3. Collision geometry: primitives (capsules, cylinders, boxes) around each link (simplified shapes).
    4. Gripper: two prismatic pads sharing one command instead of the mimicked finger linkage (docs/robot.md; a simplification:
       one prismatic gap); the gap between the pads is 0..0.09 m.
    5. Actuators: position servos named after their joints, force limited by the datasheet's effort limits;
       gains are ours (untuned to the real robot). Every robot body has gravity compensation (gravcomp=1), as the
       real arms have a passive spring counterbalance.
    6. Robot geoms collide with the world and objects (contype 2, conaffinity 1), not with each other; arm-arm
       and arm-prop clearance is the trajectory optimiser's job (mj_geomDistance ignores contype).
  Frame: base_link is the model's root, 0.051 m above the floor (the floor is at z = 0 of the parent frame).
  Licence: the pr2_description figures are BSD (Willow Garage); this file is Apache-2.0 with lfd-env.
-->
<mujoco model="pr2">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="pr2">
      <joint damping="1" armature="0.1"/>
      <default class="collision">
        <geom group="1" contype="2" conaffinity="1" rgba="0.55 0.57 0.6 1" condim="3" friction="1 0.005 0.0001"/>
        <default class="pad">
          <geom rgba="0.2 0.2 0.2 1" friction="1.5 0.005 0.0001"/>
        </default>
      </default>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" rgba="0.3 0.3 0.32 1"/>
      </default>
      <!-- Reference: docs/robot.md effort limits 30 N m (first five arm joints), 10 N m (wrists); armature is ours. -->
      <default class="pan"><joint axis="0 0 1" armature="0.5"/></default>
      <default class="lift"><joint axis="0 1 0" armature="0.5"/></default>
      <default class="uroll"><joint axis="1 0 0" armature="0.2"/></default>
      <default class="elbow"><joint axis="0 1 0" armature="0.2"/></default>
      <default class="froll"><joint axis="1 0 0" limited="false" armature="0.05"/></default>
      <default class="wflex"><joint axis="0 1 0" armature="0.05"/></default>
      <default class="wroll"><joint axis="1 0 0" limited="false" armature="0.05"/></default>
      <default class="finger"><joint type="slide" range="0 0.045" damping="5" armature="0.01"/></default>
      <default class="act_big"><position kp="2000" kv="60" forcerange="-30 30"/></default>
      <default class="act_mid"><position kp="1000" kv="30" forcerange="-30 30"/></default>
      <default class="act_roll"><position kp="300" kv="6" forcerange="-30 30"/></default>
      <default class="act_wrist"><position kp="300" kv="6" forcerange="-10 10"/></default>
      <!-- Reference: PR2 gripper max effort about 100 N across the pads; 40 N per pad here. -->
      <default class="act_finger"><position kp="2000" kv="40" forcerange="-40 40" ctrlrange="0 0.045"/></default>
    </default>
  </default>

  <worldbody>
    <body name="base_link" pos="0 0 0.051" childclass="pr2">
      <inertial pos="0 0 0.1" mass="116" diaginertia="5.6 5.6 8"/>
      <geom name="base_col" class="collision" type="box" size="0.334 0.334 0.14" pos="0 0 0.09"/>
      <geom name="torso_column_col" class="collision" type="box" size="0.12 0.1 0.45" pos="-0.17 0 0.62"/>
      <!-- Reference: torso_lift_link at base_link + (-0.05, 0, 0.739675), prismatic z 0..0.33 m. -->
      <body name="torso_lift_link" pos="-0.05 0 0.739675" gravcomp="1">
        <inertial pos="-0.1 0 -0.1" mass="36.4" diaginertia="2.8 2.8 0.4"/>
        <joint name="torso_lift_joint" type="slide" axis="0 0 1" range="0 0.33" damping="1000" armature="1"/>
        <geom name="torso_lift_col" class="collision" type="box" size="0.1 0.1 0.12" pos="-0.1 0 -0.05"/>
        <!-- Reference: head_pan at torso_lift_link + (-0.01707, 0, 0.38145), z, +-3.007 rad. -->
        <body name="head_pan_link" pos="-0.01707 0 0.38145" gravcomp="1">
          <inertial pos="0 0 0" mass="6.3" diaginertia="0.03 0.03 0.03"/>
          <joint name="head_pan_joint" axis="0 0 1" range="-3.007 3.007" damping="2"/>
          <geom name="head_pan_col" class="collision" type="cylinder" size="0.08 0.05" pos="0 0 -0.03"/>
          <!-- Reference: head_tilt at + (0.068, 0, 0), y, -0.4712..1.3963 rad (positive tilts down). -->
          <body name="head_tilt_link" pos="0.068 0 0" gravcomp="1">
            <inertial pos="0 0 0.05" mass="2" diaginertia="0.01 0.01 0.01"/>
            <joint name="head_tilt_joint" axis="0 1 0" range="-0.4712 1.3963" damping="2"/>
            <geom name="head_col" class="collision" type="box" size="0.06 0.12 0.06" pos="0 0 0.05"/>
            <!-- Reference: head_plate_frame at + (0.0232, 0, 0.0645); Kinect RGB frame at
                 head_plate_frame + (-0.170267, -0.0175, 0.227453). -->
            <body name="head_plate_frame" pos="0.0232 0 0.0645">
              <geom name="kinect_vis" class="visual" type="box" size="0.03 0.14 0.02" pos="-0.170267 -0.0175 0.207453"/>
              <site name="kinect_rgb_frame" pos="-0.170267 -0.0175 0.227453" size="0.01" group="4"/>
              <!-- MuJoCo cameras look along their -z with y up; the Kinect frame looks along x with z up.
                   Reference: 57 deg horizontal field of view at 640x480, i.e. 44.3 deg vertical. -->
              <camera name="head_camera" pos="-0.170267 -0.0175 0.227453" xyaxes="0 -1 0 0 0 1" fovy="44.3"/>
            </body>
          </body>
        </body>

      <!-- Right arm. Reference: pr2_description shoulder/upper_arm/forearm/gripper macros (docs/robot.md). -->
      <body name="r_shoulder_pan_link" pos="0 -0.188 0" gravcomp="1">
        <inertial pos="-0.001 0 -0.1" mass="25.8" diaginertia="0.87 0.87 0.2"/>  <!-- Reference: mass 25.8 kg -->
        <joint name="r_shoulder_pan_joint" class="pan" range="-2.2854 0.7146"/>  <!-- Reference: limits docs/robot.md -->
        <geom name="r_shoulder_pan_col" class="collision" type="cylinder" size="0.08 0.14" pos="0.02 0 -0.1"/>
        <body name="r_shoulder_lift_link" pos="0.1 0 0" gravcomp="1">
          <inertial pos="0.02 0 -0.03" mass="2.75" diaginertia="0.021 0.021 0.01"/>  <!-- Reference: 2.75 kg -->
          <joint name="r_shoulder_lift_joint" class="lift" range="-0.5236 1.3963"/>
          <geom name="r_shoulder_lift_col" class="collision" type="sphere" size="0.08"/>
          <body name="r_upper_arm_roll_link" gravcomp="1">
            <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
            <joint name="r_upper_arm_roll_joint" class="uroll" range="-3.9 0.8"/>
            <body name="r_upper_arm_link" gravcomp="1">
              <inertial pos="0.21 0 0" mass="6.02" diaginertia="0.015 0.09 0.09"/>  <!-- Reference: 6.02 kg -->
              <geom name="r_upper_arm_col" class="collision" type="capsule" fromto="0.06 0 0 0.34 0 0" size="0.065"/>
              <body name="r_elbow_flex_link" pos="0.4 0 0" gravcomp="1">
                <inertial pos="0.01 0 0" mass="1.9" diaginertia="0.004 0.004 0.003"/>  <!-- Reference: 1.90 kg -->
                <joint name="r_elbow_flex_joint" class="elbow" range="-2.3213 0"/>
                <geom name="r_elbow_col" class="collision" type="cylinder" size="0.055 0.05" euler="1.5708 0 0"/>
                <body name="r_forearm_roll_link" gravcomp="1">
                  <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
                  <joint name="r_forearm_roll_joint" class="froll"/>  <!-- continuous -->
                  <body name="r_forearm_link" gravcomp="1">
                    <inertial pos="0.18 0 0" mass="2.58" diaginertia="0.004 0.02 0.02"/>  <!-- Reference: 2.58 kg -->
                    <geom name="r_forearm_col" class="collision" type="capsule" fromto="0.06 0 0 0.25 0 0" size="0.05"/>
                    <body name="r_wrist_flex_link" pos="0.321 0 0" gravcomp="1">
                      <inertial pos="0 0 0" mass="0.614" diaginertia="0.0007 0.0007 0.0007"/>  <!-- Reference: 0.614 kg -->
                      <joint name="r_wrist_flex_joint" class="wflex" range="-2.18 0"/>
                      <geom name="r_wrist_flex_col" class="collision" type="cylinder" size="0.035 0.035" euler="1.5708 0 0"/>
                      <body name="r_wrist_roll_link" gravcomp="1">
                        <inertial pos="0 0 0" mass="0.1" diaginertia="0.0005 0.0005 0.0005"/>
                        <joint name="r_wrist_roll_joint" class="wroll"/>  <!-- continuous -->
                        <!-- Gripper: palm at the wrist_roll origin (docs/robot.md). -->
                        <body name="r_gripper_palm_link" gravcomp="1">
                          <inertial pos="0.06 0 0" mass="0.58" diaginertia="0.0005 0.001 0.001"/>  <!-- Reference: 0.58 kg -->
                          <geom name="r_gripper_palm_col" class="collision" type="box" size="0.045 0.04 0.025" pos="0.06 0 0"/>
                          <site name="r_gripper_tool_frame" pos="0.18 0 0" size="0.006" rgba="0 1 0 1" group="4"/>  <!-- Reference: palm + (0.18, 0, 0) -->
                          <!-- Fingers: one prismatic joint per pad, both driven by the same command; the gap between pads
                               is 0..0.09 m (docs/robot.md). The finger pivot sits at palm + 0.07691; pads span x 0.155..0.195. -->
                          <body name="r_gripper_l_finger_link" pos="0 0 0" gravcomp="1">
                            <inertial pos="0.15 0.01 0" mass="0.214" diaginertia="0.0001 0.0001 0.0001"/>  <!-- Reference: finger 0.17 + tip 0.044 kg -->
                            <joint name="r_gripper_l_finger_joint" class="finger" axis="0 1 0"/>
                            <geom name="r_gripper_l_finger_col" class="collision" type="box" size="0.04 0.005 0.01" pos="0.115 0.006 0"/>
                            <geom name="r_gripper_l_pad_col" class="pad" type="box" size="0.02 0.004 0.01" pos="0.175 0.004 0"/>
                          </body>
                          <body name="r_gripper_r_finger_link" pos="0 0 0" gravcomp="1">
                            <inertial pos="0.15 -0.01 0" mass="0.214" diaginertia="0.0001 0.0001 0.0001"/>
                            <joint name="r_gripper_r_finger_joint" class="finger" axis="0 -1 0"/>
                            <geom name="r_gripper_r_finger_col" class="collision" type="box" size="0.04 0.005 0.01" pos="0.115 -0.006 0"/>
                            <geom name="r_gripper_r_pad_col" class="pad" type="box" size="0.02 0.004 0.01" pos="0.175 -0.004 0"/>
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
      </body>

      <!-- Left arm. Reference: pr2_description shoulder/upper_arm/forearm/gripper macros (docs/robot.md). -->
      <body name="l_shoulder_pan_link" pos="0 0.188 0" gravcomp="1">
        <inertial pos="-0.001 0 -0.1" mass="25.8" diaginertia="0.87 0.87 0.2"/>  <!-- Reference: mass 25.8 kg -->
        <joint name="l_shoulder_pan_joint" class="pan" range="-0.7146 2.2854"/>  <!-- Reference: limits docs/robot.md -->
        <geom name="l_shoulder_pan_col" class="collision" type="cylinder" size="0.08 0.14" pos="0.02 0 -0.1"/>
        <body name="l_shoulder_lift_link" pos="0.1 0 0" gravcomp="1">
          <inertial pos="0.02 0 -0.03" mass="2.75" diaginertia="0.021 0.021 0.01"/>  <!-- Reference: 2.75 kg -->
          <joint name="l_shoulder_lift_joint" class="lift" range="-0.5236 1.3963"/>
          <geom name="l_shoulder_lift_col" class="collision" type="sphere" size="0.08"/>
          <body name="l_upper_arm_roll_link" gravcomp="1">
            <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
            <joint name="l_upper_arm_roll_joint" class="uroll" range="-0.8 3.9"/>
            <body name="l_upper_arm_link" gravcomp="1">
              <inertial pos="0.21 0 0" mass="6.02" diaginertia="0.015 0.09 0.09"/>  <!-- Reference: 6.02 kg -->
              <geom name="l_upper_arm_col" class="collision" type="capsule" fromto="0.06 0 0 0.34 0 0" size="0.065"/>
              <body name="l_elbow_flex_link" pos="0.4 0 0" gravcomp="1">
                <inertial pos="0.01 0 0" mass="1.9" diaginertia="0.004 0.004 0.003"/>  <!-- Reference: 1.90 kg -->
                <joint name="l_elbow_flex_joint" class="elbow" range="-2.3213 0"/>
                <geom name="l_elbow_col" class="collision" type="cylinder" size="0.055 0.05" euler="1.5708 0 0"/>
                <body name="l_forearm_roll_link" gravcomp="1">
                  <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
                  <joint name="l_forearm_roll_joint" class="froll"/>  <!-- continuous -->
                  <body name="l_forearm_link" gravcomp="1">
                    <inertial pos="0.18 0 0" mass="2.58" diaginertia="0.004 0.02 0.02"/>  <!-- Reference: 2.58 kg -->
                    <geom name="l_forearm_col" class="collision" type="capsule" fromto="0.06 0 0 0.25 0 0" size="0.05"/>
                    <body name="l_wrist_flex_link" pos="0.321 0 0" gravcomp="1">
                      <inertial pos="0 0 0" mass="0.614" diaginertia="0.0007 0.0007 0.0007"/>  <!-- Reference: 0.614 kg -->
                      <joint name="l_wrist_flex_joint" class="wflex" range="-2.18 0"/>
                      <geom name="l_wrist_flex_col" class="collision" type="cylinder" size="0.035 0.035" euler="1.5708 0 0"/>
                      <body name="l_wrist_roll_link" gravcomp="1">
                        <inertial pos="0 0 0" mass="0.1" diaginertia="0.0005 0.0005 0.0005"/>
                        <joint name="l_wrist_roll_joint" class="wroll"/>  <!-- continuous -->
                        <!-- Gripper: palm at the wrist_roll origin (docs/robot.md). -->
                        <body name="l_gripper_palm_link" gravcomp="1">
                          <inertial pos="0.06 0 0" mass="0.58" diaginertia="0.0005 0.001 0.001"/>  <!-- Reference: 0.58 kg -->
                          <geom name="l_gripper_palm_col" class="collision" type="box" size="0.045 0.04 0.025" pos="0.06 0 0"/>
                          <site name="l_gripper_tool_frame" pos="0.18 0 0" size="0.006" rgba="0 1 0 1" group="4"/>  <!-- Reference: palm + (0.18, 0, 0) -->
                          <!-- Fingers: one prismatic joint per pad, both driven by the same command; the gap between pads
                               is 0..0.09 m (docs/robot.md). The finger pivot sits at palm + 0.07691; pads span x 0.155..0.195. -->
                          <body name="l_gripper_l_finger_link" pos="0 0 0" gravcomp="1">
                            <inertial pos="0.15 0.01 0" mass="0.214" diaginertia="0.0001 0.0001 0.0001"/>  <!-- Reference: finger 0.17 + tip 0.044 kg -->
                            <joint name="l_gripper_l_finger_joint" class="finger" axis="0 1 0"/>
                            <geom name="l_gripper_l_finger_col" class="collision" type="box" size="0.04 0.005 0.01" pos="0.115 0.006 0"/>
                            <geom name="l_gripper_l_pad_col" class="pad" type="box" size="0.02 0.004 0.01" pos="0.175 0.004 0"/>
                          </body>
                          <body name="l_gripper_r_finger_link" pos="0 0 0" gravcomp="1">
                            <inertial pos="0.15 -0.01 0" mass="0.214" diaginertia="0.0001 0.0001 0.0001"/>
                            <joint name="l_gripper_r_finger_joint" class="finger" axis="0 -1 0"/>
                            <geom name="l_gripper_r_finger_col" class="collision" type="box" size="0.04 0.005 0.01" pos="0.115 -0.006 0"/>
                            <geom name="l_gripper_r_pad_col" class="pad" type="box" size="0.02 0.004 0.01" pos="0.175 -0.004 0"/>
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
      </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Position servos named after their joints. Reference for force limits: docs/robot.md effort limits. -->
    <position name="torso_lift_joint" joint="torso_lift_joint" kp="100000" kv="10000" forcerange="-10000 10000" class="pr2"/>
    <position name="head_pan_joint" joint="head_pan_joint" kp="200" kv="10" class="pr2"/>
    <position name="head_tilt_joint" joint="head_tilt_joint" kp="200" kv="10" class="pr2"/>

    <position name="l_shoulder_pan_joint" joint="l_shoulder_pan_joint" class="act_big"/>
    <position name="l_shoulder_lift_joint" joint="l_shoulder_lift_joint" class="act_big"/>
    <position name="l_upper_arm_roll_joint" joint="l_upper_arm_roll_joint" class="act_mid"/>
    <position name="l_elbow_flex_joint" joint="l_elbow_flex_joint" class="act_mid"/>
    <position name="l_forearm_roll_joint" joint="l_forearm_roll_joint" class="act_roll"/>
    <position name="l_wrist_flex_joint" joint="l_wrist_flex_joint" class="act_wrist"/>
    <position name="l_wrist_roll_joint" joint="l_wrist_roll_joint" class="act_wrist"/>
    <position name="l_gripper_l_finger_joint" joint="l_gripper_l_finger_joint" class="act_finger"/>
    <position name="l_gripper_r_finger_joint" joint="l_gripper_r_finger_joint" class="act_finger"/>

    <position name="r_shoulder_pan_joint" joint="r_shoulder_pan_joint" class="act_big"/>
    <position name="r_shoulder_lift_joint" joint="r_shoulder_lift_joint" class="act_big"/>
    <position name="r_upper_arm_roll_joint" joint="r_upper_arm_roll_joint" class="act_mid"/>
    <position name="r_elbow_flex_joint" joint="r_elbow_flex_joint" class="act_mid"/>
    <position name="r_forearm_roll_joint" joint="r_forearm_roll_joint" class="act_roll"/>
    <position name="r_wrist_flex_joint" joint="r_wrist_flex_joint" class="act_wrist"/>
    <position name="r_wrist_roll_joint" joint="r_wrist_roll_joint" class="act_wrist"/>
    <position name="r_gripper_l_finger_joint" joint="r_gripper_l_finger_joint" class="act_finger"/>
    <position name="r_gripper_r_finger_joint" joint="r_gripper_r_finger_joint" class="act_finger"/>
  </actuator>

  <!-- The home keyframe lives in the scene (lfd_env/scene.py), where the rope adds its own state. -->
</mujoco>
