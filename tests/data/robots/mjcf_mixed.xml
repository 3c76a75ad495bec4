<!-- Written for spacectl's tests: what MuJoCo's compiler resolves and the importer must read as compiled.
     A free base with two arms: three joints in one body (a hinge and a slide at anchors off the body origin,
     then a hinge), a rotated body (euler angles in degrees), a joint with a ref, a body welded to its parent,
     inertias from geoms and defaults through a class, and one arm's links in an included file. -->
<mujoco model="mixed">
  <compiler angle="degree" eulerseq="zyx" inertiafromgeom="auto"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <joint armature="0.01" damping="0.1"/>
    <default class="light">
      <geom density="300"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="target" pos="2 0 0">
      <geom type="sphere" size="0.05"/>
    </body>
    <body name="hub" pos="0 0 1" euler="10 20 30">
      <freejoint name="hub_free"/>
      <geom type="box" size="0.4 0.3 0.2" pos="0.05 0 0"/>
      <body name="shoulder" pos="0.4 0 0.1" euler="0 90 0" childclass="light">
        <joint name="yaw" axis="0 0 1" pos="0.02 0 0.05" ref="15"/>
        <joint name="reach" type="slide" axis="1 0 0" pos="0.1 0 0"/>
        <joint name="pitch" axis="0 1 0" pos="0 0.03 0"/>
        <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.04"/>
        <body name="forearm" pos="0.5 0 0">
          <joint axis="0 1 1"/>
          <geom type="capsule" fromto="0 0 0 0.4 0.1 0" size="0.03"/>
          <body name="hand" pos="0.4 0.1 0" quat="0.9 0 0.3 0.1">
            <geom type="box" size="0.05 0.04 0.03" pos="0.05 0 0"/>
          </body>
        </body>
      </body>
      <include file="mjcf_mixed_arm.xml"/>
    </body>
  </worldbody>
</mujoco>
