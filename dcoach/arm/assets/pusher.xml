<!-- Pusher scene: a red puck free to slide on the table, with real contact and friction; the arm
     pushes it out of the workspace across the bottom edge of the image (-y). -->
<mujoco model="pusher">
  <include file="table.xml"/>
  <worldbody>
    <body name="object" pos="0 0.04 0.015">
      <freejoint name="object"/>
      <!-- A 50 g plastic puck, 5 cm across and 3 cm high. -->
      <geom name="object" type="cylinder" size="0.025 0.015" mass="0.05" material="object_red"
            friction="0.4 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
