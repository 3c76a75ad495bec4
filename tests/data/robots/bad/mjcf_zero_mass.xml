<!-- An arm's first link, which moves, has no mass (its inertial says so, and no geom adds any): refused. -->
<mujoco model="zero_mass">
  <compiler inertiafromgeom="auto"/>
  <worldbody>
    <body name="base">
      <freejoint name="base_free"/>
      <geom type="box" size="0.5 0.5 0.5"/>
      <body name="link1" pos="0.5 0 0">
        <joint name="j1" axis="0 0 1"/>
        <inertial pos="0.5 0 0" mass="0" diaginertia="0 0 0"/>
        <body name="link2" pos="1 0 0">
          <joint name="j2" axis="0 0 1"/>
          <geom type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
