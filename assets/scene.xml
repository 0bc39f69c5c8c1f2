<!--
  lppa_jax world (thesis §7; docs/WORLD.md): table plane, cylinder, UR10 (published DH kinematics) and a 3-finger
  adaptive gripper in basic mode (two fingers facing one).  Primitive geoms only, so that MJX's JAX
  backend handles every contact pair; all default collisions are off and only the pairs that can touch
  are listed in <contact>.

  Body frames follow the standard DH convention: body k sits at (a_{k-1}, 0, d_{k-1}) rotated by
  Rx(alpha_{k-1}) in body k-1, and joint k turns about its local z.  Joint angles are the DH angles.
  UR10: d1 0.1273, a2 -0.612, a3 -0.5723, d4 0.163941, d5 0.1157, d6 0.0922; alpha (pi/2, 0, 0, pi/2, -pi/2, 0).

  Gripper frame (at the flange): z = approach axis (palm normal), x = closing direction, y = finger spread.
  The tool point (site "tool") is the grasp centre: where the axis of a 3.5 cm-radius cylinder sits when it
  touches the palm.  Values the thesis leaves open are explained in docs/DESIGN.md.
-->
<mujoco model="lppa_ur10_3finger">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" integrator="Euler" solver="Newton" iterations="8" ls_iterations="8" cone="pyramidal">
    <flag warmstart="enable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" condim="3" friction="1 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/>
    <default class="arm">
      <joint damping="60" armature="0.1" range="-6.2832 6.2832"/>
      <position kp="2500" forcerange="-330 330"/>
      <geom type="capsule" rgba="0.7 0.72 0.75 1"/>
    </default>
    <default class="wrist">
      <joint damping="4" armature="0.02" range="-6.2832 6.2832"/>
      <position kp="250" forcerange="-56 56"/>
      <geom type="capsule" rgba="0.7 0.72 0.75 1"/>
    </default>
    <default class="finger">
      <joint damping="0.3" armature="0.001"/>
      <position kp="15" forcerange="-3 3"/>
      <geom type="capsule" size="0.011" rgba="0.15 0.15 0.15 1" mass="0.04"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256" rgb1="0.55 0.45 0.35" rgb2="0.5 0.4 0.3"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light pos="0.6 -0.6 1.8" dir="-0.2 0.3 -1" directional="true"/>
    <camera name="overview" pos="1.9 -1.4 1.2" xyaxes="0.6 0.8 0 -0.35 0.26 0.9"/>
    <geom name="table" type="plane" size="1.5 1.5 0.02" material="table"/>

    <body name="object" pos="0.68 0 0.06">
      <freejoint name="object"/>
      <geom name="object" type="cylinder" size="0.035 0.06" mass="0.3" rgba="0.85 0.2 0.15 1"/>
    </body>

    <!-- UR10 -->
    <body name="base" pos="0 0 0">
      <geom type="cylinder" size="0.075 0.04" pos="0 0 0.04" mass="4" rgba="0.3 0.3 0.35 1"/>
      <body name="shoulder" pos="0 0 0" gravcomp="1">
        <joint name="shoulder_pan" class="arm" axis="0 0 1"/>
        <geom class="arm" fromto="0 0 0.04 0 0 0.16" size="0.075" mass="7.778"/>
        <body name="upper_arm" pos="0 0 0.1273" quat="0.70710678 0.70710678 0 0" gravcomp="1">
          <joint name="shoulder_lift" class="arm" axis="0 0 1"/>
          <geom class="arm" fromto="0 0 0.17 -0.612 0 0.17" size="0.06" mass="12.93"/>
          <body name="forearm" pos="-0.612 0 0" gravcomp="1">
            <joint name="elbow" class="arm" axis="0 0 1"/>
            <geom name="forearm" class="arm" fromto="0 0 0.04 -0.5723 0 0.04" size="0.045" mass="3.87"/>
            <body name="wrist_1" pos="-0.5723 0 0" gravcomp="1">
              <joint name="wrist_1" class="wrist" axis="0 0 1"/>
              <geom name="wrist_1" class="wrist" fromto="0 0 0.03 0 0 0.164" size="0.045" mass="1.96"/>
              <body name="wrist_2" pos="0 0 0.163941" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                <joint name="wrist_2" class="wrist" axis="0 0 1"/>
                <geom name="wrist_2" class="wrist" fromto="0 0 0 0 0 0.08" size="0.045" mass="1.96"/>
                <body name="wrist_3" pos="0 0 0.1157" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                  <joint name="wrist_3" class="wrist" axis="0 0 1"/>
                  <geom name="wrist_3" class="wrist" fromto="0 0 -0.03 0 0 0.06" size="0.045" mass="0.202"/>
                  <!-- Robotiq-3F-like gripper, 2.3 kg -->
                  <body name="gripper" pos="0 0 0.0922" gravcomp="1">
                    <geom name="palm" type="capsule" fromto="-0.05 0 0.045 0.05 0 0.045" size="0.045" mass="1.94" rgba="0.2 0.2 0.22 1"/>
                    <site name="tool" pos="0 0 0.125" size="0.008" rgba="0 1 0 0.5"/>
                    <!-- finger A (single, opposing) at +x closes toward -x -->
                    <body name="fa1" pos="0.055 0 0.09" gravcomp="1">
                      <joint name="fa1" class="finger" axis="0 -1 0" range="-0.3 1.3"/>
                      <geom name="fa1" class="finger" fromto="0 0 0 0 0 0.057"/>
                      <body name="fa2" pos="0 0 0.057" gravcomp="1">
                        <joint name="fa2" class="finger" axis="0 -1 0" range="0 1.6"/>
                        <geom name="fa2" class="finger" fromto="0 0 0 0 0 0.038"/>
                        <body name="fa3" pos="0 0 0.038" gravcomp="1">
                          <joint name="fa3" class="finger" axis="0 -1 0" range="-0.6 1.2"/>
                          <geom name="fa3" class="finger" fromto="0 0 0 0 0 0.03"/>
                        </body>
                      </body>
                    </body>
                    <!-- fingers B and C (pair) at -x close toward +x -->
                    <body name="fb1" pos="-0.055 0.035 0.09" gravcomp="1">
                      <joint name="fb1" class="finger" axis="0 1 0" range="-0.3 1.3"/>
                      <geom name="fb1" class="finger" fromto="0 0 0 0 0 0.057"/>
                      <body name="fb2" pos="0 0 0.057" gravcomp="1">
                        <joint name="fb2" class="finger" axis="0 1 0" range="0 1.6"/>
                        <geom name="fb2" class="finger" fromto="0 0 0 0 0 0.038"/>
                        <body name="fb3" pos="0 0 0.038" gravcomp="1">
                          <joint name="fb3" class="finger" axis="0 1 0" range="-0.6 1.2"/>
                          <geom name="fb3" class="finger" fromto="0 0 0 0 0 0.03"/>
                        </body>
                      </body>
                    </body>
                    <body name="fc1" pos="-0.055 -0.035 0.09" gravcomp="1">
                      <joint name="fc1" class="finger" axis="0 1 0" range="-0.3 1.3"/>
                      <geom name="fc1" class="finger" fromto="0 0 0 0 0 0.057"/>
                      <body name="fc2" pos="0 0 0.057" gravcomp="1">
                        <joint name="fc2" class="finger" axis="0 1 0" range="0 1.6"/>
                        <geom name="fc2" class="finger" fromto="0 0 0 0 0 0.038"/>
                        <body name="fc3" pos="0 0 0.038" gravcomp="1">
                          <joint name="fc3" class="finger" axis="0 1 0" range="-0.6 1.2"/>
                          <geom name="fc3" class="finger" fromto="0 0 0 0 0 0.03"/>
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

  <contact>
    <pair name="object_table" geom1="object" geom2="table"/>
    <pair name="object_palm" geom1="object" geom2="palm"/>
    <pair name="object_fa1" geom1="object" geom2="fa1"/>
    <pair name="object_fa2" geom1="object" geom2="fa2"/>
    <pair name="object_fa3" geom1="object" geom2="fa3"/>
    <pair name="object_fb1" geom1="object" geom2="fb1"/>
    <pair name="object_fb2" geom1="object" geom2="fb2"/>
    <pair name="object_fb3" geom1="object" geom2="fb3"/>
    <pair name="object_fc1" geom1="object" geom2="fc1"/>
    <pair name="object_fc2" geom1="object" geom2="fc2"/>
    <pair name="object_fc3" geom1="object" geom2="fc3"/>
    <pair name="object_wrist_3" geom1="object" geom2="wrist_3"/>
    <pair name="object_wrist_2" geom1="object" geom2="wrist_2"/>
    <pair name="object_wrist_1" geom1="object" geom2="wrist_1"/>
    <pair name="object_forearm" geom1="object" geom2="forearm"/>
  </contact>

  <actuator>
    <position name="shoulder_pan" class="arm" joint="shoulder_pan"/>
    <position name="shoulder_lift" class="arm" joint="shoulder_lift"/>
    <position name="elbow" class="arm" joint="elbow"/>
    <position name="wrist_1" class="wrist" joint="wrist_1"/>
    <position name="wrist_2" class="wrist" joint="wrist_2"/>
    <position name="wrist_3" class="wrist" joint="wrist_3"/>
    <position name="fa1" class="finger" joint="fa1"/>
    <position name="fa2" class="finger" joint="fa2"/>
    <position name="fa3" class="finger" joint="fa3"/>
    <position name="fb1" class="finger" joint="fb1"/>
    <position name="fb2" class="finger" joint="fb2"/>
    <position name="fb3" class="finger" joint="fb3"/>
    <position name="fc1" class="finger" joint="fc1"/>
    <position name="fc2" class="finger" joint="fc2"/>
    <position name="fc3" class="finger" joint="fc3"/>
  </actuator>
</mujoco>
