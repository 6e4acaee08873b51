<!-- 6x4 tractor (Volvo VN770 class): the sprung unit's body, its visual geometry and the fifth-wheel site.
     vehicle/model.py sets mass, inertia and positions from the parameter set (values here are placeholders for
     viewing this file alone) and adds the three axles with their wheels from one axle builder.
     Frame: origin on the ground under the steer axle, x forward, y left, z up (ISO 8855). -->
<mujoco model="tractor">
  <compiler angle="radian"/>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    <body name="tractor" pos="0 0 0">
      <freejoint name="tractor_free"/>
      <inertial pos="-1.922 0 1.0" mass="6755" diaginertia="7362.5 23244.1 21043.3"/>
      <geom name="tractor_rails" type="box" size="3.2 0.43 0.12" pos="-3.0 0 0.95" rgba="0.2 0.2 0.25 1"/>
      <geom name="tractor_cab" type="box" size="1.4 1.25 1.5" pos="-0.6 0 2.35" rgba="0.7 0.1 0.1 1"/>
      <geom name="tractor_hood" type="box" size="0.9 1.0 0.6" pos="1.3 0 1.45" rgba="0.7 0.1 0.1 1"/>
      <geom name="tractor_fifth_wheel" type="cylinder" size="0.6 0.05" pos="-5.05282 0 1.05" rgba="0.1 0.1 0.1 1"/>
      <site name="fifth_wheel" pos="-5.05282 0 1.1" size="0.1"/>
    </body>
  </worldbody>
</mujoco>
