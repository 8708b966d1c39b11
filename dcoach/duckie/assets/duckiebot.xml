<!-- A Duckiebot: two driven wheels on velocity actuators, a rear caster, its camera.
     Sizes from gym-duckietown's simulator: wheelbase 0.102 m, wheel radius 0.0318 m, 0.18 m long,
     0.13 m wide, the camera 0.066 m ahead of the wheels' axle and 0.108 m above the floor, pitched
     19.15 degrees down, 75 degrees vertical field over a 160x120 frame. The body's frame is on the
     axle's midpoint (the centre of rotation), +x forward, +z up; dcoach.duckie.scene places it on
     the road with a free joint. -->
<mujoco model="duckiebot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="duckiebot">
      <joint damping="0.0005" armature="0.0002"/>
      <!-- Wheel speed [rad/s] as the control; force = kv (target - speed), about 25 ms to follow a
           step at the robot's mass. The torque limit keeps a wheel below slipping on the floor. -->
      <velocity kv="0.02" forcerange="-0.15 0.15" ctrlrange="-27 27"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" rgba="0.5 0.5 0.5 0.3"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="chassis_yellow" rgba="0.95 0.8 0.1 1"/>
    <material name="tyre_black" rgba="0.08 0.08 0.08 1"/>
    <material name="board_green" rgba="0.1 0.45 0.2 1"/>
    <material name="camera_black" rgba="0.05 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <body name="duckiebot" childclass="duckiebot" pos="0 0 0.0318">
      <!-- About a kilogram, its centre of mass behind the axle over the caster and the battery. -->
      <inertial pos="-0.03 0 0.03" mass="1.0" diaginertia="0.0025 0.0035 0.004"/>
      <geom name="chassis" class="visual" type="box" size="0.09 0.04 0.03" pos="-0.024 0 0.03" material="chassis_yellow"/>
      <geom name="board" class="visual" type="box" size="0.06 0.045 0.004" pos="-0.03 0 0.064" material="board_green"/>
      <geom name="camera_housing" class="visual" type="box" size="0.008 0.012 0.012" pos="0.062 0 0.076" material="camera_black"/>
      <geom name="chassis_collision" class="collision" type="box" size="0.09 0.04 0.03" pos="-0.024 0 0.03" contype="0" conaffinity="0"/>
      <camera name="onboard" pos="0.066 0 0.0762" xyaxes="0 -1 0 0.32803 0 0.94467"
              resolution="160 120" sensorsize="0.0048 0.0036" focal="0.0023457 0.0023457"/>
      <!-- Frictionless caster ball: it only carries the rear. -->
      <geom name="caster" class="collision" type="sphere" size="0.01" pos="-0.1 0 -0.0218" condim="1" priority="1"/>
      <geom name="caster_visual" class="visual" type="sphere" size="0.01" pos="-0.1 0 -0.0218" material="camera_black"/>
      <body name="left_wheel" pos="0 0.051 0">
        <inertial pos="0 0 0" mass="0.03" diaginertia="8e-6 1.5e-5 8e-6"/>
        <joint name="left_wheel" type="hinge" axis="0 1 0"/>
        <geom name="left_wheel" class="collision" type="cylinder" size="0.0318 0.01" euler="1.5707963 0 0" friction="1.0 0.005 0.0001" condim="3"/>
        <geom name="left_tyre" class="visual" type="cylinder" size="0.0318 0.01" euler="1.5707963 0 0" material="tyre_black"/>
      </body>
      <body name="right_wheel" pos="0 -0.051 0">
        <inertial pos="0 0 0" mass="0.03" diaginertia="8e-6 1.5e-5 8e-6"/>
        <joint name="right_wheel" type="hinge" axis="0 1 0"/>
        <geom name="right_wheel" class="collision" type="cylinder" size="0.0318 0.01" euler="1.5707963 0 0" friction="1.0 0.005 0.0001" condim="3"/>
        <geom name="right_tyre" class="visual" type="cylinder" size="0.0318 0.01" euler="1.5707963 0 0" material="tyre_black"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="duckiebot" joint="left_wheel"/>
    <velocity name="right_wheel" class="duckiebot" joint="right_wheel"/>
  </actuator>
</mujoco>
