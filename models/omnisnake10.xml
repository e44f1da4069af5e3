<mujoco model="omnisnake10">
  <compiler angle="radian"/>

  <worldbody>
    <body name="head" pos="0 0 0.1">
      <joint name="head_free" type="free"/>
      <geom name="head_link" size="0.035 0.05" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="capsule" contype="2" conaffinity="2045" solref="0.005" rgba="0.85 0.45 0.15 1" mass="0.3"/>
      <geom name="head_leg0" size="0.004 0.045" pos="-0.04 0.015 -0.045" type="capsule" contype="0" conaffinity="0" rgba="0.6 0.6 0.6 1" mass="0"/>
      <geom name="head_support0" size="0.01" pos="-0.04 0.015 -0.09" contype="2" conaffinity="2045" condim="1" priority="2" solref="0.005" rgba="0.6 0.6 0.6 1" mass="0"/>
      <geom name="head_leg1" size="0.004 0.045" pos="0.04 0.015 -0.045" type="capsule" contype="0" conaffinity="0" rgba="0.6 0.6 0.6 1" mass="0"/>
      <geom name="head_support1" size="0.01" pos="0.04 0.015 -0.09" contype="2" conaffinity="2045" condim="1" priority="2" solref="0.005" rgba="0.6 0.6 0.6 1" mass="0"/>
      <geom name="head_leg2" size="0.004 0.045" pos="0 0.085 -0.045" type="capsule" contype="0" conaffinity="0" rgba="0.6 0.6 0.6 1" mass="0"/>
      <geom name="head_support2" size="0.01" pos="0 0.085 -0.09" contype="2" conaffinity="2045" condim="1" priority="2" solref="0.005" rgba="0.6 0.6 0.6 1" mass="0"/>
      <site name="head_point"/>
      <site name="head_tip" pos="0 0.1 0"/>
      <body name="unit0" pos="0 0.1 0">
        <joint name="unit0_roll" armature="0.002" axis="0 1 0"/>
        <joint name="unit0_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
        <joint name="unit0_yaw" range="-1.5708 1.5708" armature="0.002"/>
        <geom name="unit0_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="4" conaffinity="2043" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
        <site name="unit0_centre" pos="0 0.05 0"/>
        <body name="unit0_roller0" pos="0 0.05 -0.079854">
          <joint name="unit0_roller0_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
        </body>
        <body name="unit0_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
          <joint name="unit0_roller1_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
        </body>
        <body name="unit0_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
          <joint name="unit0_roller2_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
        </body>
        <body name="unit0_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
          <joint name="unit0_roller3_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
        </body>
        <body name="unit0_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
          <joint name="unit0_roller4_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
        </body>
        <body name="unit0_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
          <joint name="unit0_roller5_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
        </body>
        <body name="unit0_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
          <joint name="unit0_roller6_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
        </body>
        <body name="unit0_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
          <joint name="unit0_roller7_spin" damping="1e-05" axis="1 0 0"/>
          <geom name="unit0_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="4" conaffinity="2043" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
        </body>
        <body name="unit1" pos="0 0.1 0">
          <joint name="unit1_roll" armature="0.002" axis="0 1 0"/>
          <joint name="unit1_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
          <joint name="unit1_yaw" range="-1.5708 1.5708" armature="0.002"/>
          <geom name="unit1_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="8" conaffinity="2039" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
          <site name="unit1_centre" pos="0 0.05 0"/>
          <body name="unit1_roller0" pos="0 0.05 -0.079854">
            <joint name="unit1_roller0_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
          </body>
          <body name="unit1_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
            <joint name="unit1_roller1_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
          </body>
          <body name="unit1_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
            <joint name="unit1_roller2_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
          </body>
          <body name="unit1_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
            <joint name="unit1_roller3_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
          </body>
          <body name="unit1_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
            <joint name="unit1_roller4_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
          </body>
          <body name="unit1_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
            <joint name="unit1_roller5_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
          </body>
          <body name="unit1_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
            <joint name="unit1_roller6_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
          </body>
          <body name="unit1_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
            <joint name="unit1_roller7_spin" damping="1e-05" axis="1 0 0"/>
            <geom name="unit1_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="8" conaffinity="2039" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
          </body>
          <body name="unit2" pos="0 0.1 0">
            <joint name="unit2_roll" armature="0.002" axis="0 1 0"/>
            <joint name="unit2_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
            <joint name="unit2_yaw" range="-1.5708 1.5708" armature="0.002"/>
            <geom name="unit2_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="16" conaffinity="2031" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
            <site name="unit2_centre" pos="0 0.05 0"/>
            <body name="unit2_roller0" pos="0 0.05 -0.079854">
              <joint name="unit2_roller0_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
            </body>
            <body name="unit2_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
              <joint name="unit2_roller1_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
            </body>
            <body name="unit2_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
              <joint name="unit2_roller2_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
            </body>
            <body name="unit2_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
              <joint name="unit2_roller3_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
            </body>
            <body name="unit2_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
              <joint name="unit2_roller4_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
            </body>
            <body name="unit2_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
              <joint name="unit2_roller5_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
            </body>
            <body name="unit2_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
              <joint name="unit2_roller6_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
            </body>
            <body name="unit2_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
              <joint name="unit2_roller7_spin" damping="1e-05" axis="1 0 0"/>
              <geom name="unit2_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="16" conaffinity="2031" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
            </body>
            <body name="unit3" pos="0 0.1 0">
              <joint name="unit3_roll" armature="0.002" axis="0 1 0"/>
              <joint name="unit3_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
              <joint name="unit3_yaw" range="-1.5708 1.5708" armature="0.002"/>
              <geom name="unit3_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="32" conaffinity="2015" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
              <site name="unit3_centre" pos="0 0.05 0"/>
              <body name="unit3_roller0" pos="0 0.05 -0.079854">
                <joint name="unit3_roller0_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
              </body>
              <body name="unit3_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
                <joint name="unit3_roller1_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
              </body>
              <body name="unit3_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
                <joint name="unit3_roller2_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
              </body>
              <body name="unit3_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
                <joint name="unit3_roller3_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
              </body>
              <body name="unit3_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
                <joint name="unit3_roller4_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
              </body>
              <body name="unit3_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
                <joint name="unit3_roller5_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
              </body>
              <body name="unit3_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
                <joint name="unit3_roller6_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
              </body>
              <body name="unit3_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
                <joint name="unit3_roller7_spin" damping="1e-05" axis="1 0 0"/>
                <geom name="unit3_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="32" conaffinity="2015" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
              </body>
              <body name="unit4" pos="0 0.1 0">
                <joint name="unit4_roll" armature="0.002" axis="0 1 0"/>
                <joint name="unit4_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
                <joint name="unit4_yaw" range="-1.5708 1.5708" armature="0.002"/>
                <geom name="unit4_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="64" conaffinity="1983" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
                <site name="unit4_centre" pos="0 0.05 0"/>
                <body name="unit4_roller0" pos="0 0.05 -0.079854">
                  <joint name="unit4_roller0_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                </body>
                <body name="unit4_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
                  <joint name="unit4_roller1_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                </body>
                <body name="unit4_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
                  <joint name="unit4_roller2_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                </body>
                <body name="unit4_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
                  <joint name="unit4_roller3_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                </body>
                <body name="unit4_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
                  <joint name="unit4_roller4_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                </body>
                <body name="unit4_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
                  <joint name="unit4_roller5_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                </body>
                <body name="unit4_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
                  <joint name="unit4_roller6_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                </body>
                <body name="unit4_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
                  <joint name="unit4_roller7_spin" damping="1e-05" axis="1 0 0"/>
                  <geom name="unit4_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="64" conaffinity="1983" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                </body>
                <body name="unit5" pos="0 0.1 0">
                  <joint name="unit5_roll" armature="0.002" axis="0 1 0"/>
                  <joint name="unit5_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
                  <joint name="unit5_yaw" range="-1.5708 1.5708" armature="0.002"/>
                  <geom name="unit5_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="128" conaffinity="1919" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
                  <site name="unit5_centre" pos="0 0.05 0"/>
                  <body name="unit5_roller0" pos="0 0.05 -0.079854">
                    <joint name="unit5_roller0_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                  </body>
                  <body name="unit5_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
                    <joint name="unit5_roller1_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                  </body>
                  <body name="unit5_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
                    <joint name="unit5_roller2_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                  </body>
                  <body name="unit5_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
                    <joint name="unit5_roller3_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                  </body>
                  <body name="unit5_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
                    <joint name="unit5_roller4_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                  </body>
                  <body name="unit5_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
                    <joint name="unit5_roller5_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                  </body>
                  <body name="unit5_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
                    <joint name="unit5_roller6_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                  </body>
                  <body name="unit5_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
                    <joint name="unit5_roller7_spin" damping="1e-05" axis="1 0 0"/>
                    <geom name="unit5_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="128" conaffinity="1919" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                  </body>
                  <body name="unit6" pos="0 0.1 0">
                    <joint name="unit6_roll" armature="0.002" axis="0 1 0"/>
                    <joint name="unit6_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
                    <joint name="unit6_yaw" range="-1.5708 1.5708" armature="0.002"/>
                    <geom name="unit6_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="256" conaffinity="1791" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
                    <site name="unit6_centre" pos="0 0.05 0"/>
                    <body name="unit6_roller0" pos="0 0.05 -0.079854">
                      <joint name="unit6_roller0_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                    </body>
                    <body name="unit6_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
                      <joint name="unit6_roller1_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                    </body>
                    <body name="unit6_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
                      <joint name="unit6_roller2_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                    </body>
                    <body name="unit6_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
                      <joint name="unit6_roller3_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                    </body>
                    <body name="unit6_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
                      <joint name="unit6_roller4_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                    </body>
                    <body name="unit6_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
                      <joint name="unit6_roller5_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                    </body>
                    <body name="unit6_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
                      <joint name="unit6_roller6_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                    </body>
                    <body name="unit6_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
                      <joint name="unit6_roller7_spin" damping="1e-05" axis="1 0 0"/>
                      <geom name="unit6_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="256" conaffinity="1791" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                    </body>
                    <body name="unit7" pos="0 0.1 0">
                      <joint name="unit7_roll" armature="0.002" axis="0 1 0"/>
                      <joint name="unit7_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
                      <joint name="unit7_yaw" range="-1.5708 1.5708" armature="0.002"/>
                      <geom name="unit7_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="512" conaffinity="1535" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
                      <site name="unit7_centre" pos="0 0.05 0"/>
                      <body name="unit7_roller0" pos="0 0.05 -0.079854">
                        <joint name="unit7_roller0_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                      </body>
                      <body name="unit7_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
                        <joint name="unit7_roller1_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                      </body>
                      <body name="unit7_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
                        <joint name="unit7_roller2_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                      </body>
                      <body name="unit7_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
                        <joint name="unit7_roller3_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                      </body>
                      <body name="unit7_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
                        <joint name="unit7_roller4_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                      </body>
                      <body name="unit7_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
                        <joint name="unit7_roller5_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                      </body>
                      <body name="unit7_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
                        <joint name="unit7_roller6_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                      </body>
                      <body name="unit7_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
                        <joint name="unit7_roller7_spin" damping="1e-05" axis="1 0 0"/>
                        <geom name="unit7_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="512" conaffinity="1535" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                      </body>
                      <body name="unit8" pos="0 0.1 0">
                        <joint name="unit8_roll" armature="0.002" axis="0 1 0"/>
                        <joint name="unit8_pitch" range="-1.5708 2.0944" armature="0.002" axis="1 0 0"/>
                        <joint name="unit8_yaw" range="-1.5708 1.5708" armature="0.002"/>
                        <geom name="unit8_body" size="0.035 0.045" pos="0 0.05 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="1024" conaffinity="1023" solref="0.005" rgba="0.25 0.45 0.75 1" mass="0.3"/>
                        <site name="unit8_centre" pos="0 0.05 0"/>
                        <body name="unit8_roller0" pos="0 0.05 -0.079854">
                          <joint name="unit8_roller0_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller0_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                        </body>
                        <body name="unit8_roller1" pos="0.0564653 0.05 -0.0564653" quat="0.92388 0 -0.382683 0">
                          <joint name="unit8_roller1_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller1_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                        </body>
                        <body name="unit8_roller2" pos="0.079854 0.05 0" quat="0.707107 0 -0.707107 0">
                          <joint name="unit8_roller2_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller2_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                        </body>
                        <body name="unit8_roller3" pos="0.0564653 0.05 0.0564653" quat="0.382683 0 -0.92388 0">
                          <joint name="unit8_roller3_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller3_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                        </body>
                        <body name="unit8_roller4" pos="0 0.05 0.079854" quat="0 0 -1 0">
                          <joint name="unit8_roller4_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller4_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                        </body>
                        <body name="unit8_roller5" pos="-0.0564653 0.05 0.0564653" quat="-0.382683 0 -0.92388 0">
                          <joint name="unit8_roller5_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller5_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
                        </body>
                        <body name="unit8_roller6" pos="-0.079854 0.05 0" quat="-0.707107 0 -0.707107 0">
                          <joint name="unit8_roller6_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller6_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.12 0.12 0.12 1" mass="0.01"/>
                        </body>
                        <body name="unit8_roller7" pos="-0.0564653 0.05 -0.0564653" quat="-0.92388 0 -0.382683 0">
                          <joint name="unit8_roller7_spin" damping="1e-05" axis="1 0 0"/>
                          <geom name="unit8_roller7_geom" size="0.0481303 0.02 0.02" type="ellipsoid" contype="1024" conaffinity="1023" solref="0.005" rgba="0.55 0.55 0.55 1" mass="0.01"/>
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

  <tendon>
    <fixed name="unit0_drive0" springlength="0">
      <joint joint="unit0_roll" coef="1"/>
    </fixed>
    <fixed name="unit0_drive1" springlength="0">
      <joint joint="unit0_pitch" coef="1"/>
      <joint joint="unit0_yaw" coef="1"/>
    </fixed>
    <fixed name="unit0_drive2" springlength="0">
      <joint joint="unit0_pitch" coef="1"/>
      <joint joint="unit0_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit1_drive0" springlength="0">
      <joint joint="unit1_roll" coef="1"/>
    </fixed>
    <fixed name="unit1_drive1" springlength="0">
      <joint joint="unit1_pitch" coef="1"/>
      <joint joint="unit1_yaw" coef="1"/>
    </fixed>
    <fixed name="unit1_drive2" springlength="0">
      <joint joint="unit1_pitch" coef="1"/>
      <joint joint="unit1_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit2_drive0" springlength="0">
      <joint joint="unit2_roll" coef="1"/>
    </fixed>
    <fixed name="unit2_drive1" springlength="0">
      <joint joint="unit2_pitch" coef="1"/>
      <joint joint="unit2_yaw" coef="1"/>
    </fixed>
    <fixed name="unit2_drive2" springlength="0">
      <joint joint="unit2_pitch" coef="1"/>
      <joint joint="unit2_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit3_drive0" springlength="0">
      <joint joint="unit3_roll" coef="1"/>
    </fixed>
    <fixed name="unit3_drive1" springlength="0">
      <joint joint="unit3_pitch" coef="1"/>
      <joint joint="unit3_yaw" coef="1"/>
    </fixed>
    <fixed name="unit3_drive2" springlength="0">
      <joint joint="unit3_pitch" coef="1"/>
      <joint joint="unit3_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit4_drive0" springlength="0">
      <joint joint="unit4_roll" coef="1"/>
    </fixed>
    <fixed name="unit4_drive1" springlength="0">
      <joint joint="unit4_pitch" coef="1"/>
      <joint joint="unit4_yaw" coef="1"/>
    </fixed>
    <fixed name="unit4_drive2" springlength="0">
      <joint joint="unit4_pitch" coef="1"/>
      <joint joint="unit4_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit5_drive0" springlength="0">
      <joint joint="unit5_roll" coef="1"/>
    </fixed>
    <fixed name="unit5_drive1" springlength="0">
      <joint joint="unit5_pitch" coef="1"/>
      <joint joint="unit5_yaw" coef="1"/>
    </fixed>
    <fixed name="unit5_drive2" springlength="0">
      <joint joint="unit5_pitch" coef="1"/>
      <joint joint="unit5_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit6_drive0" springlength="0">
      <joint joint="unit6_roll" coef="1"/>
    </fixed>
    <fixed name="unit6_drive1" springlength="0">
      <joint joint="unit6_pitch" coef="1"/>
      <joint joint="unit6_yaw" coef="1"/>
    </fixed>
    <fixed name="unit6_drive2" springlength="0">
      <joint joint="unit6_pitch" coef="1"/>
      <joint joint="unit6_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit7_drive0" springlength="0">
      <joint joint="unit7_roll" coef="1"/>
    </fixed>
    <fixed name="unit7_drive1" springlength="0">
      <joint joint="unit7_pitch" coef="1"/>
      <joint joint="unit7_yaw" coef="1"/>
    </fixed>
    <fixed name="unit7_drive2" springlength="0">
      <joint joint="unit7_pitch" coef="1"/>
      <joint joint="unit7_yaw" coef="-1"/>
    </fixed>
    <fixed name="unit8_drive0" springlength="0">
      <joint joint="unit8_roll" coef="1"/>
    </fixed>
    <fixed name="unit8_drive1" springlength="0">
      <joint joint="unit8_pitch" coef="1"/>
      <joint joint="unit8_yaw" coef="1"/>
    </fixed>
    <fixed name="unit8_drive2" springlength="0">
      <joint joint="unit8_pitch" coef="1"/>
      <joint joint="unit8_yaw" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <general name="unit0_motor0" tendon="unit0_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit0_motor1" tendon="unit0_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit0_motor2" tendon="unit0_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit1_motor0" tendon="unit1_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit1_motor1" tendon="unit1_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit1_motor2" tendon="unit1_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit2_motor0" tendon="unit2_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit2_motor1" tendon="unit2_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit2_motor2" tendon="unit2_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit3_motor0" tendon="unit3_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit3_motor1" tendon="unit3_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit3_motor2" tendon="unit3_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit4_motor0" tendon="unit4_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit4_motor1" tendon="unit4_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit4_motor2" tendon="unit4_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit5_motor0" tendon="unit5_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit5_motor1" tendon="unit5_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit5_motor2" tendon="unit5_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit6_motor0" tendon="unit6_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit6_motor1" tendon="unit6_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit6_motor2" tendon="unit6_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit7_motor0" tendon="unit7_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit7_motor1" tendon="unit7_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit7_motor2" tendon="unit7_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit8_motor0" tendon="unit8_drive0" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit8_motor1" tendon="unit8_drive1" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
    <general name="unit8_motor2" tendon="unit8_drive2" ctrlrange="-5 5" ctrllimited="true" forcelimited="true" forcerange="-5 5" input="vel" biastype="affine" gainprm="5" biasprm="0 0 -5"/>
  </actuator>

  <custom>
    <numeric name="collision_free_bend_range" size="5" data="-0.69103 0.69103 -0.69103 0.69103 0.69103"/>
  </custom>
</mujoco>
