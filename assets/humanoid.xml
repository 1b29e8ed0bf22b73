<!--
COSMO-Phys humanoid: the canonical 21-joint skeleton (see shared/DESIGN.md) as a MuJoCo model.

Conventions
  * World: Z up, metres, ground z = 0 (the floor lives in scene.xml). The character faces +x, left is +y.
  * One body per canonical joint, named exactly like the joint. Every body frame origin sits AT the
    anatomical joint centre, so inverse kinematics can pull body origins onto mocap joint positions;
    segment geoms hang from the origin toward the child. In the home pose every body frame is
    aligned with the world (x forward, y left, z up); hinge axes are along the body's own x, y, z.
  * Angles in this file are in degrees (compiler angle="degree"); qpos/ctrl are radians as always.
  * The axes are NOT mirrored between sides: for the x (roll) and z (yaw) hinges the same anatomical
    motion has opposite signs on the left and right, and their ranges are mirrored accordingly.
  * Sign of the y (pitch) hinges, rotation about +y (left), right-handed:
      trunk, neck, head, clavicle : positive = bend forward (flexion).
      hip, shoulder               : positive = limb swings backward (extension); flexion is negative.
      knee (axis +y)              : positive = flexion, the shank rotates so the foot goes back. 0..150.
      elbow (axis -y)             : positive = flexion, the hand comes forward. 0..150.
      ankle, toe                  : positive = plantarflexion (toes down).
    x hinges: positive = the limb end moves toward +y (left hip/shoulder: abduction; right: adduction).
    z hinges: positive = counter-clockwise seen from above (left hip: external rotation, toes out).
  * Hinge order inside a body (the Euler sequence, outermost first) is chosen so that the middle
    hinge, whose +-90 deg is the gimbal singularity, is one with a small range:
      trunk, neck, head, clavicles, hips, ankles: y, x, z (singular at 90 deg ab/adduction or roll)
      shoulders: y, z, x (singular at 90 deg twist; arm-forward and arm-sideways poses stay regular)
      wrists: z, y, x (singular at 90 deg deviation, which the +-40 deg range excludes)
  * Segment masses: Dempster fractions (Winter, Biomechanics and Motor Control of Human Movement)
    of a 70 kg adult, set with explicit geom masses (inertia from geom shape, uniform density).
-->
<mujoco model="cosmo_humanoid">
  <compiler angle="degree" autolimits="true"/>

  <!-- 300 Hz physics: 10 steps per 30 Hz control/mocap frame. implicitfast integrates joint damping
       and the actuators' kv implicitly; Newton converges in a few iterations on foot contacts. -->
  <option timestep="0.0033333333333333335" integrator="implicitfast" solver="Newton" cone="pyramidal"
          iterations="50" ls_iterations="20"/>

  <default>
    <default class="humanoid">
      <!-- One geom per segment that both collides and renders (group 1); no separate visual layer. -->
      <geom type="capsule" group="1" condim="3" friction="1 0.005 0.0001" rgba="0.78 0.62 0.48 1"/>
      <joint type="hinge" limited="true" damping="1" armature="0.01"/>
      <position ctrllimited="true" forcelimited="true" inheritrange="1"/>

      <!-- Collision classes (contype/conaffinity bits):
             bit 1: the world (floor has the default contype=conaffinity=1): every geom touches it.
             bit 2: left leg, bit 4: right leg.
           Self-collision is ON only between the left and right leg (thigh, shank, foot, toes), so a
           foot cannot pass through the support leg, which is a real implausibility of generated
           motion. It is OFF for the trunk and arms: clips retargeted from other skeletons routinely
           bring the hands and forearms into the trunk/thigh volume (hands on hips, arms crossed,
           proportion mismatch), and penalising that in physics would make tracking fail for reasons
           that say nothing about the motion's plausibility. The <contact><exclude> list below
           still covers every adjacent or rest-overlapping pair, so switching full self-collision on
           (contype=conaffinity=1 everywhere) gives no contact in the home pose (a test checks it). -->
      <default class="upper">
        <geom contype="0" conaffinity="1"/>
      </default>
      <default class="l_leg">
        <geom contype="2" conaffinity="5"/>
        <default class="l_foot">
          <geom type="box" friction="1 0.005 0.0001" condim="3" rgba="0.35 0.35 0.4 1"/>
        </default>
      </default>
      <default class="r_leg">
        <geom contype="4" conaffinity="3"/>
        <default class="r_foot">
          <geom type="box" friction="1 0.005 0.0001" condim="3" rgba="0.35 0.35 0.4 1"/>
        </default>
      </default>

      <!-- Joint groups: passive damping/armature and the matching position servo (kv = kp / 10).
           Legs/spine are stiff enough for passive standing (2 x ankle kp > m g h ~ 620 Nm/rad). -->
      <default class="spine">
        <joint damping="2" armature="0.03"/>
        <position kp="400" kv="40" forcerange="-300 300"/>
      </default>
      <default class="neck">
        <joint damping="0.5" armature="0.01"/>
        <position kp="50" kv="5" forcerange="-50 50"/>
      </default>
      <default class="clavicle">
        <joint damping="0.5" armature="0.01"/>
        <position kp="150" kv="15" forcerange="-100 100"/>
      </default>
      <default class="shoulder">
        <joint damping="0.5" armature="0.02"/>
        <position kp="150" kv="15" forcerange="-120 120"/>
      </default>
      <default class="elbow">
        <joint damping="0.5" armature="0.01"/>
        <position kp="120" kv="12" forcerange="-80 80"/>
      </default>
      <default class="wrist">
        <joint damping="0.2" armature="0.005"/>
        <position kp="20" kv="2" forcerange="-20 20"/>
      </default>
      <default class="hip">
        <joint damping="2" armature="0.03"/>
        <position kp="500" kv="50" forcerange="-300 300"/>
      </default>
      <default class="knee">
        <joint damping="2" armature="0.03"/>
        <position kp="500" kv="50" forcerange="-300 300"/>
      </default>
      <default class="ankle">
        <joint damping="1" armature="0.02"/>
        <position kp="500" kv="50" forcerange="-200 200"/>
      </default>
      <default class="toe">
        <joint damping="0.5" armature="0.01"/>
        <position kp="40" kv="4" forcerange="-50 50"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="pelvis" pos="0 0 0.93" childclass="humanoid">
      <!-- Side view from the character's right, following the centre of mass. -->
      <camera name="track" mode="trackcom" pos="0 -3.5 0.3" xyaxes="1 0 0 0 0.2 1"/>
      <freejoint name="root"/>
      <geom name="pelvis" class="upper" fromto="0 -0.06 0 0 0.06 0" size="0.09" mass="9.94"/>

      <body name="spine" pos="0 0 0.10">
        <joint name="spine_y" class="spine" axis="0 1 0" range="-30 60"/>
        <joint name="spine_x" class="spine" axis="1 0 0" range="-30 30"/>
        <joint name="spine_z" class="spine" axis="0 0 1" range="-35 35"/>
        <geom name="abdomen" class="upper" fromto="0 -0.055 0.03 0 0.055 0.03" size="0.085" mass="9.73"/>

        <body name="chest" pos="0 0 0.15">
          <joint name="chest_y" class="spine" axis="0 1 0" range="-25 45"/>
          <joint name="chest_x" class="spine" axis="1 0 0" range="-25 25"/>
          <joint name="chest_z" class="spine" axis="0 0 1" range="-30 30"/>
          <geom name="chest" class="upper" fromto="0 -0.03 0.08 0 0.03 0.08" size="0.10" mass="14.12"/>

          <body name="neck" pos="0 0 0.16">
            <joint name="neck_y" class="neck" axis="0 1 0" range="-40 50"/>
            <joint name="neck_x" class="neck" axis="1 0 0" range="-35 35"/>
            <joint name="neck_z" class="neck" axis="0 0 1" range="-60 60"/>
            <geom name="neck" class="upper" fromto="0 0 0 0 0 0.07" size="0.05" mass="1.0"/>

            <body name="head" pos="0 0 0.07">
              <joint name="head_y" class="neck" axis="0 1 0" range="-40 40"/>
              <joint name="head_x" class="neck" axis="1 0 0" range="-30 30"/>
              <joint name="head_z" class="neck" axis="0 0 1" range="-50 50"/>
              <geom name="head_neck" class="upper" fromto="0 0 0 0.01 0 0.10" size="0.045" mass="0.37"/>
              <!-- Skull: top at 1.41 + 0.19 + 0.10 = 1.70 m in the home pose. -->
              <geom name="head" class="upper" type="sphere" pos="0.02 0 0.19" size="0.10" mass="4.3"/>
            </body>
          </body>

          <body name="l_clavicle" pos="0 0.05 0.12">
            <joint name="l_clavicle_y" class="clavicle" axis="0 1 0" range="-15 15"/>
            <joint name="l_clavicle_x" class="clavicle" axis="1 0 0" range="-15 30"/>
            <joint name="l_clavicle_z" class="clavicle" axis="0 0 1" range="-25 25"/>
            <geom name="l_clavicle" class="upper" fromto="0 0.02 0.015 0 0.11 0.085" size="0.03" mass="0.5"/>

            <!-- Arms hang about 3 deg outward so that they clear the trunk at rest. -->
            <body name="l_shoulder" pos="0 0.13 0.10">
              <joint name="l_shoulder_y" class="shoulder" axis="0 1 0" range="-180 60"/>
              <joint name="l_shoulder_z" class="shoulder" axis="0 0 1" range="-90 90"/>
              <joint name="l_shoulder_x" class="shoulder" axis="1 0 0" range="-90 180"/>
              <geom name="l_upper_arm" class="upper" fromto="0 0 -0.02 0 0.014 -0.25" size="0.045" mass="1.96"/>

              <body name="l_elbow" pos="0 0.015 -0.27">
                <joint name="l_elbow_y" class="elbow" axis="0 -1 0" range="0 150"/>
                <geom name="l_forearm" class="upper" fromto="0 0 -0.02 0 0.009 -0.23" size="0.035" mass="1.12"/>

                <body name="l_wrist" pos="0 0.01 -0.25">
                  <joint name="l_wrist_z" class="wrist" axis="0 0 1" range="-90 90"/>
                  <joint name="l_wrist_y" class="wrist" axis="0 1 0" range="-40 40"/>
                  <joint name="l_wrist_x" class="wrist" axis="1 0 0" range="-70 70"/>
                  <geom name="l_hand" class="upper" type="box" pos="0 0 -0.09" size="0.04 0.015 0.08" mass="0.42"/>
                </body>
              </body>
            </body>
          </body>

          <body name="r_clavicle" pos="0 -0.05 0.12">
            <joint name="r_clavicle_y" class="clavicle" axis="0 1 0" range="-15 15"/>
            <joint name="r_clavicle_x" class="clavicle" axis="1 0 0" range="-30 15"/>
            <joint name="r_clavicle_z" class="clavicle" axis="0 0 1" range="-25 25"/>
            <geom name="r_clavicle" class="upper" fromto="0 -0.02 0.015 0 -0.11 0.085" size="0.03" mass="0.5"/>

            <body name="r_shoulder" pos="0 -0.13 0.10">
              <joint name="r_shoulder_y" class="shoulder" axis="0 1 0" range="-180 60"/>
              <joint name="r_shoulder_z" class="shoulder" axis="0 0 1" range="-90 90"/>
              <joint name="r_shoulder_x" class="shoulder" axis="1 0 0" range="-180 90"/>
              <geom name="r_upper_arm" class="upper" fromto="0 0 -0.02 0 -0.014 -0.25" size="0.045" mass="1.96"/>

              <body name="r_elbow" pos="0 -0.015 -0.27">
                <joint name="r_elbow_y" class="elbow" axis="0 -1 0" range="0 150"/>
                <geom name="r_forearm" class="upper" fromto="0 0 -0.02 0 -0.009 -0.23" size="0.035" mass="1.12"/>

                <body name="r_wrist" pos="0 -0.01 -0.25">
                  <joint name="r_wrist_z" class="wrist" axis="0 0 1" range="-90 90"/>
                  <joint name="r_wrist_y" class="wrist" axis="0 1 0" range="-40 40"/>
                  <joint name="r_wrist_x" class="wrist" axis="1 0 0" range="-70 70"/>
                  <geom name="r_hand" class="upper" type="box" pos="0 0 -0.09" size="0.04 0.015 0.08" mass="0.42"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="l_hip" pos="0 0.09 -0.05">
        <joint name="l_hip_y" class="hip" axis="0 1 0" range="-140 40"/>
        <joint name="l_hip_x" class="hip" axis="1 0 0" range="-35 60"/>
        <joint name="l_hip_z" class="hip" axis="0 0 1" range="-40 50"/>
        <geom name="l_thigh" class="l_leg" fromto="0 0 -0.04 0 0 -0.36" size="0.065" mass="7.0"/>

        <body name="l_knee" pos="0 0 -0.41">
          <joint name="l_knee_y" class="knee" axis="0 1 0" range="0 150"/>
          <geom name="l_shin" class="l_leg" fromto="0 0 -0.02 0 0 -0.33" size="0.05" mass="3.255"/>

          <!-- Ankle joint 0.08 m above the ground; foot box from heel (x -0.055) to the ball. -->
          <body name="l_ankle" pos="0 0 -0.39">
            <joint name="l_ankle_y" class="ankle" axis="0 1 0" range="-40 55"/>
            <joint name="l_ankle_x" class="ankle" axis="1 0 0" range="-30 30"/>
            <joint name="l_ankle_z" class="ankle" axis="0 0 1" range="-30 30"/>
            <geom name="l_foot" class="l_foot" pos="0.035 0 -0.05" size="0.09 0.045 0.03" mass="0.8"/>

            <!-- Ball of the foot: 0.13 m ahead of the ankle, 0.02 m above the ground. -->
            <body name="l_toe" pos="0.13 0 -0.06">
              <joint name="l_toe_y" class="toe" axis="0 1 0" range="-70 40"/>
              <geom name="l_toes" class="l_foot" pos="0.03 0 -0.005" size="0.03 0.045 0.015" mass="0.215"/>
            </body>
          </body>
        </body>
      </body>

      <body name="r_hip" pos="0 -0.09 -0.05">
        <joint name="r_hip_y" class="hip" axis="0 1 0" range="-140 40"/>
        <joint name="r_hip_x" class="hip" axis="1 0 0" range="-60 35"/>
        <joint name="r_hip_z" class="hip" axis="0 0 1" range="-50 40"/>
        <geom name="r_thigh" class="r_leg" fromto="0 0 -0.04 0 0 -0.36" size="0.065" mass="7.0"/>

        <body name="r_knee" pos="0 0 -0.41">
          <joint name="r_knee_y" class="knee" axis="0 1 0" range="0 150"/>
          <geom name="r_shin" class="r_leg" fromto="0 0 -0.02 0 0 -0.33" size="0.05" mass="3.255"/>

          <body name="r_ankle" pos="0 0 -0.39">
            <joint name="r_ankle_y" class="ankle" axis="0 1 0" range="-40 55"/>
            <joint name="r_ankle_x" class="ankle" axis="1 0 0" range="-30 30"/>
            <joint name="r_ankle_z" class="ankle" axis="0 0 1" range="-30 30"/>
            <geom name="r_foot" class="r_foot" pos="0.035 0 -0.05" size="0.09 0.045 0.03" mass="0.8"/>

            <body name="r_toe" pos="0.13 0 -0.06">
              <joint name="r_toe_y" class="toe" axis="0 1 0" range="-70 40"/>
              <geom name="r_toes" class="r_foot" pos="0.03 0 -0.005" size="0.03 0.045 0.015" mass="0.215"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- Adjacent (parent-child) bodies. MuJoCo already filters parent-child pairs; listed so that the
         model does not depend on that flag. -->
    <exclude body1="pelvis" body2="spine"/>
    <exclude body1="spine" body2="chest"/>
    <exclude body1="chest" body2="neck"/>
    <exclude body1="neck" body2="head"/>
    <exclude body1="chest" body2="l_clavicle"/>
    <exclude body1="l_clavicle" body2="l_shoulder"/>
    <exclude body1="l_shoulder" body2="l_elbow"/>
    <exclude body1="l_elbow" body2="l_wrist"/>
    <exclude body1="chest" body2="r_clavicle"/>
    <exclude body1="r_clavicle" body2="r_shoulder"/>
    <exclude body1="r_shoulder" body2="r_elbow"/>
    <exclude body1="r_elbow" body2="r_wrist"/>
    <exclude body1="pelvis" body2="l_hip"/>
    <exclude body1="l_hip" body2="l_knee"/>
    <exclude body1="l_knee" body2="l_ankle"/>
    <exclude body1="l_ankle" body2="l_toe"/>
    <exclude body1="pelvis" body2="r_hip"/>
    <exclude body1="r_hip" body2="r_knee"/>
    <exclude body1="r_knee" body2="r_ankle"/>
    <exclude body1="r_ankle" body2="r_toe"/>
    <!-- Non-adjacent bodies: neck/clavicles overlap at rest; the others are within about 1 cm at rest
         and their crude capsules interpenetrate around the joint in ordinary motion (head nod, arm
         abduction, hip flexion). Real contacts (heel on thigh, hand on trunk) are not excluded. -->
    <exclude body1="neck" body2="l_clavicle"/>
    <exclude body1="neck" body2="r_clavicle"/>
    <exclude body1="chest" body2="l_shoulder"/>
    <exclude body1="chest" body2="r_shoulder"/>
    <exclude body1="spine" body2="l_hip"/>
    <exclude body1="spine" body2="r_hip"/>
    <exclude body1="chest" body2="head"/>
  </contact>

  <actuator>
    <position name="spine_y" joint="spine_y" class="spine"/>
    <position name="spine_x" joint="spine_x" class="spine"/>
    <position name="spine_z" joint="spine_z" class="spine"/>
    <position name="chest_y" joint="chest_y" class="spine"/>
    <position name="chest_x" joint="chest_x" class="spine"/>
    <position name="chest_z" joint="chest_z" class="spine"/>
    <position name="neck_y" joint="neck_y" class="neck"/>
    <position name="neck_x" joint="neck_x" class="neck"/>
    <position name="neck_z" joint="neck_z" class="neck"/>
    <position name="head_y" joint="head_y" class="neck"/>
    <position name="head_x" joint="head_x" class="neck"/>
    <position name="head_z" joint="head_z" class="neck"/>
    <position name="l_clavicle_y" joint="l_clavicle_y" class="clavicle"/>
    <position name="l_clavicle_x" joint="l_clavicle_x" class="clavicle"/>
    <position name="l_clavicle_z" joint="l_clavicle_z" class="clavicle"/>
    <position name="l_shoulder_y" joint="l_shoulder_y" class="shoulder"/>
    <position name="l_shoulder_z" joint="l_shoulder_z" class="shoulder"/>
    <position name="l_shoulder_x" joint="l_shoulder_x" class="shoulder"/>
    <position name="l_elbow_y" joint="l_elbow_y" class="elbow"/>
    <position name="l_wrist_z" joint="l_wrist_z" class="wrist"/>
    <position name="l_wrist_y" joint="l_wrist_y" class="wrist"/>
    <position name="l_wrist_x" joint="l_wrist_x" class="wrist"/>
    <position name="r_clavicle_y" joint="r_clavicle_y" class="clavicle"/>
    <position name="r_clavicle_x" joint="r_clavicle_x" class="clavicle"/>
    <position name="r_clavicle_z" joint="r_clavicle_z" class="clavicle"/>
    <position name="r_shoulder_y" joint="r_shoulder_y" class="shoulder"/>
    <position name="r_shoulder_z" joint="r_shoulder_z" class="shoulder"/>
    <position name="r_shoulder_x" joint="r_shoulder_x" class="shoulder"/>
    <position name="r_elbow_y" joint="r_elbow_y" class="elbow"/>
    <position name="r_wrist_z" joint="r_wrist_z" class="wrist"/>
    <position name="r_wrist_y" joint="r_wrist_y" class="wrist"/>
    <position name="r_wrist_x" joint="r_wrist_x" class="wrist"/>
    <position name="l_hip_y" joint="l_hip_y" class="hip"/>
    <position name="l_hip_x" joint="l_hip_x" class="hip"/>
    <position name="l_hip_z" joint="l_hip_z" class="hip"/>
    <position name="l_knee_y" joint="l_knee_y" class="knee"/>
    <position name="l_ankle_y" joint="l_ankle_y" class="ankle"/>
    <position name="l_ankle_x" joint="l_ankle_x" class="ankle"/>
    <position name="l_ankle_z" joint="l_ankle_z" class="ankle"/>
    <position name="l_toe_y" joint="l_toe_y" class="toe"/>
    <position name="r_hip_y" joint="r_hip_y" class="hip"/>
    <position name="r_hip_x" joint="r_hip_x" class="hip"/>
    <position name="r_hip_z" joint="r_hip_z" class="hip"/>
    <position name="r_knee_y" joint="r_knee_y" class="knee"/>
    <position name="r_ankle_y" joint="r_ankle_y" class="ankle"/>
    <position name="r_ankle_x" joint="r_ankle_x" class="ankle"/>
    <position name="r_ankle_z" joint="r_ankle_z" class="ankle"/>
    <position name="r_toe_y" joint="r_toe_y" class="toe"/>
  </actuator>

  <keyframe>
    <!-- Standing: pelvis at 0.93 m (foot bottoms at z = 0), identity orientation, all hinges 0. -->
    <key name="home"
         qpos="0 0 0.93 1 0 0 0
               0 0 0  0 0 0  0 0 0  0 0 0
               0 0 0  0 0 0  0  0 0 0
               0 0 0  0 0 0  0  0 0 0
               0 0 0  0  0 0 0  0
               0 0 0  0  0 0 0  0"
         ctrl="0 0 0  0 0 0  0 0 0  0 0 0
               0 0 0  0 0 0  0  0 0 0
               0 0 0  0 0 0  0  0 0 0
               0 0 0  0  0 0 0  0
               0 0 0  0  0 0 0  0"/>
  </keyframe>
</mujoco>
