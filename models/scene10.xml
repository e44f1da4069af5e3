<mujoco model="scene10">
  <include file="omnisnake10.xml"/>

  <compiler angle="radian"/>

  <option impratio="10" integrator="implicitfast" cone="elliptic"/>

  <visual>
    <global azimuth="135" elevation="-30" offwidth="1280" offheight="720"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <asset>
    <texture type="skybox" colorspace="auto" name="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" colorspace="auto" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texrepeat="5 5" texuniform="true" reflectance="0.2"/>
  </asset>

  <worldbody>
    <geom name="floor" size="0 0 0.05" type="plane" priority="1" solref="0.005" material="groundplane"/>
    <camera name="track" quat="-0.334703 -0.185529 0.447905 0.808043" pos="-0.719593 1.22927 0.735903" mode="trackcom"/>
    <camera name="side" quat="0.953717 0.300706 0 0" pos="0 -0.247443 1.18128" mode="trackcom"/>
    <camera name="low" quat="0.777146 0.62932 0 0" pos="0 -0.546722 0.324545" mode="trackcom"/>
    <camera name="top" pos="0 0.509677 1.7" mode="trackcom"/>
    <light name="top_light" pos="0 0 3" diffuse="0.6 0.6 0.6" type="directional"/>
    <light name="fill_light" castshadow="false" pos="1 -1 2" dir="-0.408248 0.408248 -0.816497" diffuse="0.3 0.3 0.3"/>
  </worldbody>
</mujoco>
