<!-- The workbench shared by every arm scene: a table, the workspace the end effector is taught
     over, lights, the overhead camera, and the site "arm_mount" where dcoach.arm.model attaches
     the arm (names prefixed "arm/"). World frame: origin at the workspace centre on the table top,
     +x to the image's right, +y to the image's top. Scenes include this file and add objects. -->
<mujoco model="table">
  <compiler angle="radian" autolimits="true"/>
  <!-- 1 ms steps: MuJoCo finds a contact only after a step has carried the geoms into each other,
       and the arm's tip, flung at its top speed (up to 4.6 m/s), moves 9 mm in a 2 ms step; 1 ms
       halves that, and the arm's 2.5 mm contact margin (assets/arm3dof.xml) takes up most of the
       rest. It doubles the physics' cost: about 0.2 ms more an env step. -->
  <option timestep="0.001"/>

  <visual>
    <!-- No shadows and no multisampling: they dominate CPU render time (see shared/facts.md). -->
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.35 0.35 0.35" specular="0 0 0"/>
  </visual>

  <default>
    <!-- Stiff contacts for every scene geom (the table, the pusher's puck), critically damped.
         MuJoCo's default time constant of 20 ms lets the arm's servos, which push with their
         full 2.5 Nm at any error, press a link 15-20 mm into the table. 3 ms is three timesteps:
         at 2 ms (two steps, the stiffest MuJoCo integrates) the light puck rocks and hops about
         1.5 mm off the table while it is pushed; at 4 ms a tip arriving at the arm's top speed
         sinks 3 mm in. The arm's geoms carry the same value (assets/arm3dof.xml), since a
         contact takes the mean of its two geoms'. -->
    <geom solref="0.003 1"/>
    <default class="scene_visual">
      <geom contype="0" conaffinity="0" group="2"/>
    </default>
  </default>

  <asset>
    <material name="table_wood" rgba="0.55 0.45 0.35 1"/>
    <material name="workspace_mat" rgba="0.75 0.72 0.66 1"/>
    <material name="object_red" rgba="0.9 0.1 0.1 1"/>
  </asset>

  <worldbody>
    <light name="top" pos="0 0 1.2" dir="0 0 -1" directional="true" castshadow="false" diffuse="0.3 0.3 0.3"/>
    <geom name="table" type="box" size="0.4 0.4 0.01" pos="0 0.05 -0.01" material="table_wood"
          friction="0.4 0.005 0.0001"/>
    <!-- The workspace: actions of +-1 reach its edges (dcoach.arm.workspace reads its size). -->
    <geom name="workspace" class="scene_visual" type="box" size="0.12 0.09 0.0005" pos="0 0 0.0005"
          material="workspace_mat"/>
    <!-- Straight down on the workspace from 0.6 m, seeing 0.347 x 0.26 m of the table. Defined by
         its intrinsics (a 4.8 x 3.6 mm sensor behind an 8.33 mm lens) so that its field is the
         same at every render size: a 64x64 render is the 640x480 frame squashed, as a resized
         real camera frame is. -->
    <camera name="overhead" pos="0 0 0.6" xyaxes="1 0 0 0 1 0" resolution="640 480"
            sensorsize="0.0048 0.0036" focal="0.008326 0.008326"/>
    <!-- Where the arm is attached: a site rather than a frame, so that dm_control's PyMJCF, which
         attaches models at sites, loads the scenes too. -->
    <site name="arm_mount" pos="0 0.21 0" euler="0 0 -1.5707963" size="0.005" group="5" rgba="0 0 0 0"/>
  </worldbody>
</mujoco>
