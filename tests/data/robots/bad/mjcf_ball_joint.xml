<!-- A free-floating base with a one-link arm whose joint is a ball joint: refused at the joint. -->
<mujoco model="ball_joint">
  <worldbody>
    <body name="base">
      <freejoint name="base_free"/>
      <geom type="box" size="0.5 0.5 0.5"/>
      <body name="link1" pos="0.5 0 0">
        <joint name="shoulder" type="ball"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
      </body>
    </body>
  </worldbody>
</mujoco>
