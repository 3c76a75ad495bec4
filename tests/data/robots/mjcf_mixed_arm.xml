<!-- The second arm of mjcf_mixed.xml, included into its hub body. -->
<mujoco>
  <body name="left1" pos="0 0.3 0" axisangle="1 0 0 -90">
    <joint name="left_j1" axis="0 0 1"/>
    <geom type="capsule" fromto="0 0 0 0 0 0.4" size="0.03"/>
    <body name="left2" pos="0 0 0.4">
      <joint name="left_j2" axis="1 0 0" pos="0 0 0.02"/>
      <geom type="capsule" fromto="0 0 0 0 0.3 0" size="0.03"/>
    </body>
  </body>
</mujoco>
