# A servicer spacecraft carrying two manipulators nobody here wrote, read from the vendored URDF files of
# example-robot-data 6.0.0 (vendor/README.md has their sources and licenses): a Universal Robots UR5 and a
# Franka Emika Panda, on the +x face of a 1.2 m cube, 0.7 m apart. The base is a uniform 400 kg cube
# (I = m a^2 / 6 = 96 kg m^2); each file's root link joins it (spacectl.formats.robot_compose). The Panda's
# two fingers are locked at zero: one is a mimic of the other, which spacectl does not model, so the hand
# and fingers are one rigid body on link 7. DOFs are named ur5_<joint> and panda_joint<i>.
name: servicer_ur5_panda
description: A 400 kg servicer carrying a UR5 and a Franka Panda (URDFs from example-robot-data 6.0.0)
base:
  kind: spatial
  mass: 400.0
  inertia: {xx: 96.0, yy: 96.0, zz: 96.0}
arms:
  ur5:
    file: vendor/ur_description/ur5_robot.urdf
    mount: {position: [0.6, 0.35, 0.0], rpy_deg: [0.0, 90.0, 0.0]}
  panda:
    file: vendor/panda_description/panda.urdf
    lock: [panda_finger_joint1, panda_finger_joint2]
    mount: {position: [0.6, -0.35, 0.0], rpy_deg: [0.0, 90.0, 0.0]}
