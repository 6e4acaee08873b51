<!-- 53-ft van semitrailer or tank semitrailer: the sprung unit's body (tare) and the payload body welded to it (the
     van's payload block, or the tank's liquid at its static CG: vehicle/model.py _van_body, _tank_body). Names get the prefix
     "trailer_" when vehicle/model.py attaches this file at the fifth wheel. Structure only: vehicle/model.py sets
     masses, inertias and the payload's position, draws the box and the payload block from the parameter set
     (parameters/trailer_body.toml, payload.toml) and adds the two axles with dual wheels.
     Frame: origin at the kingpin, x forward, y left, z up; the kingpin sits on the tractor's fifth wheel. -->
<mujoco model="trailer">
  <compiler angle="radian"/>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    <body name="body">
      <geom name="kingpin" type="cylinder" size="0.05 0.05" rgba="0.1 0.1 0.1 1"/>
      <body name="payload"/>
    </body>
  </worldbody>
</mujoco>
