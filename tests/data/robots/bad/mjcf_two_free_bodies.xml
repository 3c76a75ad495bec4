<!-- Two bodies with a free joint each: a robot has one base; refused at the second free joint. -->
<mujoco model="two_free_bodies">
  <worldbody>
    <body name="base">
      <freejoint name="base_free"/>
      <geom type="box" size="0.5 0.5 0.5"/>
      <body name="link1" pos="0.5 0 0">
        <joint name="j1" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
      </body>
    </body>
    <body name="target" pos="3 0 0">
      <freejoint name="target_free"/>
      <geom type="sphere" size="0.1"/>
    </body>
  </worldbody>
</mujoco>
