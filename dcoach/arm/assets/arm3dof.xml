<!-- A 3-DoF desktop servo arm: base yaw, shoulder pitch, elbow pitch.
     Proportions of a hobby servo arm (links of 17 cm, shoulder 6 cm above the table),
     position actuators with servo-like stiffness and stall torque. The arm reaches along
     its own +x axis; scenes attach it where they want it. -->
<mujoco model="arm3dof">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="arm3dof">
      <joint damping="0.3" armature="0.005"/>
      <position kp="40" kv="0.8" forcerange="-2.5 2.5"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <!-- Contacts as stiff as the scenes' (solref: assets/table.xml), and a 2.5 mm margin: a
           link's contact engages that far before the surfaces touch, so that a tip arriving at
           the arm's top speed (up to 4.6 m/s, 4.6 mm in one 1 ms step) is stopped with less
           than 2 mm of overlap. At rest the links keep that gap to the table and the puck; the
           tip's marker (15 mm against the 12 mm collision sphere) hides it. -->
      <default class="collision">
        <geom group="3" rgba="0.5 0.5 0.5 0.3" solref="0.003 1" margin="0.0025"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="servo_black" rgba="0.15 0.15 0.17 1"/>
    <material name="link_grey" rgba="0.72 0.74 0.78 1"/>
    <material name="marker_blue" rgba="0.1 0.35 1.0 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="arm3dof">
      <geom name="base_visual" class="visual" type="cylinder" size="0.045 0.015" pos="0 0 0.015" material="servo_black"/>
      <body name="turret" pos="0 0 0.03">
        <inertial pos="0 0 0.015" mass="0.15" diaginertia="6e-5 6e-5 6e-5"/>
        <joint name="base_yaw" axis="0 0 1" range="-2.5 2.5"/>
        <geom name="turret_visual" class="visual" type="box" size="0.025 0.02 0.015" pos="0 0 0.015" material="servo_black"/>
        <body name="upper_arm" pos="0 0 0.03">
          <inertial pos="0 0 0.085" mass="0.08" diaginertia="2e-4 2e-4 1e-5"/>
          <joint name="shoulder" axis="0 1 0" range="-1.7 1.7"/>
          <geom name="upper_arm_visual" class="visual" type="capsule" fromto="0 0 0 0 0 0.17" size="0.012" material="link_grey"/>
          <geom name="upper_arm_collision" class="collision" type="capsule" fromto="0 0 0 0 0 0.17" size="0.012"/>
          <body name="forearm" pos="0 0 0.17">
            <inertial pos="0 0 0.08" mass="0.06" diaginertia="1.5e-4 1.5e-4 8e-6"/>
            <joint name="elbow" axis="0 1 0" range="-2.6 2.6"/>
            <geom name="elbow_visual" class="visual" type="cylinder" size="0.016 0.018" quat="0.7071068 0.7071068 0 0" material="servo_black"/>
            <!-- The link ends short of the marker, joined to it by a thin tip, so that the camera
                 sees almost the whole marker sphere. -->
            <geom name="forearm_visual" class="visual" type="capsule" fromto="0 0 0 0 0 0.13" size="0.007" material="link_grey"/>
            <geom name="tip_visual" class="visual" type="cylinder" fromto="0 0 0.13 0 0 0.165" size="0.0025" material="link_grey"/>
            <geom name="forearm_collision" class="collision" type="capsule" fromto="0 0 0 0 0 0.155" size="0.009"/>
            <geom name="tip_collision" class="collision" type="sphere" size="0.012" pos="0 0 0.17"/>
            <geom name="ee_marker" class="visual" type="sphere" size="0.015" pos="0 0 0.17" material="marker_blue"/>
            <site name="ee" pos="0 0 0.17" size="0.004" rgba="1 1 1 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="base_yaw" class="arm3dof" joint="base_yaw" ctrlrange="-2.5 2.5"/>
    <position name="shoulder" class="arm3dof" joint="shoulder" ctrlrange="-1.7 1.7"/>
    <position name="elbow" class="arm3dof" joint="elbow" ctrlrange="-2.6 2.6"/>
  </actuator>

  <keyframe>
    <!-- End effector 3 cm above the table, 21 cm in front of the base: the workspace centre. -->
    <key name="home" qpos="0 0.815 1.794" ctrl="0 0.815 1.794"/>
  </keyframe>
</mujoco>
