<!-- Reacher scene: a red disc moves over the table (a mocap body, since it is moved along a
     path rather than pushed); the end effector must stay over it. -->
<mujoco model="reacher">
  <include file="table.xml"/>
  <worldbody>
    <body name="object" mocap="true" pos="0 0 0.005">
      <geom name="object" class="scene_visual" type="cylinder" size="0.016 0.005" material="object_red"/>
    </body>
  </worldbody>
</mujoco>
