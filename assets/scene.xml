<!--
COSMO-Phys scene: the humanoid on a flat ground plane at z = 0 (Z up, metres).
The tracking camera "track" (trackcom, side view from the character's right) lives on the pelvis in
humanoid.xml, so that every scene that includes the robot gets it.
-->
<mujoco model="cosmo_scene">
  <include file="humanoid.xml"/>

  <statistic center="0 0 0.9" extent="2.0"/>

  <visual>
    <global offwidth="1920" offheight="1080" azimuth="120" elevation="-15"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5" specular="0 0 0"/>
    <quality shadowsize="4096"/>
    <map znear="0.01"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.6 0.7 0.85" rgb2="0.05 0.08 0.12"
             width="512" height="512"/>
    <texture name="checker" type="2d" builtin="checker" rgb1="0.22 0.28 0.34" rgb2="0.14 0.18 0.22"
             mark="edge" markrgb="0.4 0.45 0.5" width="512" height="512"/>
    <material name="floor" texture="checker" texrepeat="1 1" texuniform="true" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="-0.3 0.2 -1" diffuse="0.7 0.7 0.7"
           specular="0.1 0.1 0.1" castshadow="true"/>
    <light name="fill" pos="3 -3 4" dir="-1 1 -1.3" diffuse="0.3 0.3 0.3" specular="0 0 0"
           castshadow="false"/>
    <!-- Infinite ground plane; contype = conaffinity = 1 touches every humanoid geom (see humanoid.xml). -->
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" condim="3"
          friction="1 0.005 0.0001" contype="1" conaffinity="1" group="0"/>
  </worldbody>
</mujoco>
