<!-- 53-ft van semitrailer: the sprung unit's body (tare), the payload body welded to it, visual geometry. Names get
     the prefix "trailer_" when vehicle/model.py attaches this file at the fifth wheel.
     vehicle/model.py sets masses, inertias and positions from the parameter set and adds the two axles with dual
     wheels. Frame: origin at the kingpin, x forward, y left, z up; the kingpin sits on the tractor's fifth wheel. -->
<mujoco model="trailer">
  <compiler angle="radian"/>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    <body name="body" pos="0 0 0">
      <inertial pos="-6.5 0 0.25" mass="5152" diaginertia="5000 90000 90000"/>
      <geom name="box" type="box" size="8.077 1.295 1.35" pos="-7.163 0 1.45" rgba="0.85 0.85 0.85 0.6"/>
      <geom name="kingpin" type="cylinder" size="0.05 0.05" pos="0 0 0" rgba="0.1 0.1 0.1 1"/>
      <body name="payload" pos="-7.163 0 1.59">
        <inertial pos="0 0 0" mass="20434" diaginertia="20000 440000 440000"/>
        <geom name="payload_box" type="box" size="7.9 1.2 1.49" rgba="0.8 0.6 0.3 0.5"/>
      </body>
    </body>
  </worldbody>
</mujoco>
