<!-- Two one-link arms whose joints are coupled by an equality constraint: refused at the constraint. -->
<mujoco model="equality">
  <worldbody>
    <body name="base">
      <freejoint name="base_free"/>
      <geom type="box" size="0.5 0.5 0.5"/>
      <body name="left" pos="0 0.5 0">
        <joint name="left_j1" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0 1 0" size="0.05"/>
      </body>
      <body name="right" pos="0 -0.5 0">
        <joint name="right_j1" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0 -1 0" size="0.05"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="left_j1" joint2="right_j1"/>
  </equality>
</mujoco>
