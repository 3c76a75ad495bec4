<!-- A base whose inertia MuJoCo would infer from a mesh file that is not there: refused at the mesh. -->
<mujoco model="missing_mesh">
  <asset>
    <mesh name="hull" file="no_such_hull.stl"/>
  </asset>
  <worldbody>
    <body name="base">
      <freejoint name="base_free"/>
      <geom type="mesh" mesh="hull"/>
      <body name="link1" pos="0.5 0 0">
        <joint name="j1" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.05"/>
      </body>
    </body>
  </worldbody>
</mujoco>
