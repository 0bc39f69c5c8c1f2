<!-- Hand-only model for the preliminary study (thesis ch. 5, §5.2.2): a palm capsule and three fingers of
     three capsule phalanges each, two fingers facing one (Robotiq 3-Finger in basic mode).  Palm normal is
     +z; fingers grow along +z and flex towards each other (A, B towards -y, C towards +y).  The palm face
     and the inner faces of the phalanges carry dark rubber pads, so the palm side and the back of the hand
     look different, as a human palm and back do.  Independent of the project's gripper in assets/scene.xml. -->
<mujoco model="preliminary_hand">
  <compiler angle="radian"/>
  <visual>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <global offwidth="256" offheight="256"/>
  </visual>
  <default>
    <joint type="hinge" axis="1 0 0" range="-0.6 1.6" damping="1"/>
    <geom contype="0" conaffinity="0"/>
    <default class="link">
      <geom type="capsule" size="0.011" rgba="0.72 0.72 0.75 1"/>
    </default>
    <default class="pad">
      <geom type="box" rgba="0.12 0.12 0.12 1"/>
    </default>
  </default>
  <worldbody>
    <light name="key" pos="0.3 0.3 0.6" dir="-0.5 -0.5 -1" diffuse="0.6 0.6 0.6" directional="true"/>
    <body name="palm" pos="0 0 0">
      <geom name="palm" type="capsule" fromto="-0.035 0 0 0.035 0 0" size="0.04" rgba="0.55 0.55 0.6 1"/>
      <geom name="palm_pad" class="pad" pos="0 0 0.036" size="0.045 0.028 0.006"/>
      <!-- finger A (left of the pair): flexes towards -y -->
      <body name="fingerA_1" pos="-0.035 0.03 0.035">
        <joint name="fingerA_j1" axis="1 0 0"/>
        <geom class="link" fromto="0 0 0 0 0 0.04"/>
        <geom class="pad" pos="0 -0.009 0.02" size="0.008 0.003 0.014"/>
        <body name="fingerA_2" pos="0 0 0.04">
          <joint name="fingerA_j2" axis="1 0 0"/>
          <geom class="link" fromto="0 0 0 0 0 0.032"/>
          <geom class="pad" pos="0 -0.009 0.016" size="0.008 0.003 0.011"/>
          <body name="fingerA_3" pos="0 0 0.032">
            <joint name="fingerA_j3" axis="1 0 0"/>
            <geom class="link" fromto="0 0 0 0 0 0.025"/>
            <geom class="pad" pos="0 -0.009 0.012" size="0.008 0.003 0.009"/>
          </body>
        </body>
      </body>
      <!-- finger B (right of the pair): flexes towards -y -->
      <body name="fingerB_1" pos="0.035 0.03 0.035">
        <joint name="fingerB_j1" axis="1 0 0"/>
        <geom class="link" fromto="0 0 0 0 0 0.04"/>
        <geom class="pad" pos="0 -0.009 0.02" size="0.008 0.003 0.014"/>
        <body name="fingerB_2" pos="0 0 0.04">
          <joint name="fingerB_j2" axis="1 0 0"/>
          <geom class="link" fromto="0 0 0 0 0 0.032"/>
          <geom class="pad" pos="0 -0.009 0.016" size="0.008 0.003 0.011"/>
          <body name="fingerB_3" pos="0 0 0.032">
            <joint name="fingerB_j3" axis="1 0 0"/>
            <geom class="link" fromto="0 0 0 0 0 0.025"/>
            <geom class="pad" pos="0 -0.009 0.012" size="0.008 0.003 0.009"/>
          </body>
        </body>
      </body>
      <!-- finger C (the thumb, facing A and B): flexes towards +y -->
      <body name="fingerC_1" pos="0 -0.03 0.035">
        <joint name="fingerC_j1" axis="-1 0 0"/>
        <geom class="link" fromto="0 0 0 0 0 0.04"/>
        <geom class="pad" pos="0 0.009 0.02" size="0.008 0.003 0.014"/>
        <body name="fingerC_2" pos="0 0 0.04">
          <joint name="fingerC_j2" axis="-1 0 0"/>
          <geom class="link" fromto="0 0 0 0 0 0.032"/>
          <geom class="pad" pos="0 0.009 0.016" size="0.008 0.003 0.011"/>
          <body name="fingerC_3" pos="0 0 0.032">
            <joint name="fingerC_j3" axis="-1 0 0"/>
            <geom class="link" fromto="0 0 0 0 0 0.025"/>
            <geom class="pad" pos="0 0.009 0.012" size="0.008 0.003 0.009"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
