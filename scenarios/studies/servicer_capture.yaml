# A robot nobody here wrote: a servicer carrying a UR5 and a Franka Panda (../robots/servicer_ur5_panda.yaml,
# their URDF files vendored from example-robot-data 6.0.0) moves both end effectors to grasp poses while the
# base keeps station, under the paper's three controllers, Eq. 42-like disturbances on the six base DOFs and
# the 13 joints, and a 2 kg object in each hand that the controllers' model does not know (as in Case C).
#
# Goals: the end-effector poses of the joint angles ur5 [20, -70, 80, -100, -90, 10] deg and panda
# [15, -20, 10, -110, 5, 100, 30] deg (forward kinematics, rounded to 1e-5 m and 1e-4 deg), reached by IK
# with the base held: the 6-joint UR5 exactly, the 7-joint Panda at the posture nearest its initial one.
# Gains by the rule of the spatial capture (../spatial/three_arm_capture.yaml), relative to the nominal
# inertia at the initial state, not tuned to any result: CTC KP = 400 H_ii, KD = 40 H_ii (omega_n = 20
# rad/s, zeta = 1), the TDE's Hbar = 0.05 H_ii, the switching gains 0.5 on the base and 0.3 on
# the joints, lambda = 5 and psi = 0.05 as there; every controller samples at 1 ms.
name: servicer_capture
description: "A UR5 and a Panda on a free-flying servicer grasp two poses (imported URDFs, beyond the paper)"
robot: ../robots/servicer_ur5_panda.yaml
payload:
  ur5:
    plant: {mass: 2.0, com: [0.0, 0.0, 0.05], inertia: {xx: 0.004, yy: 0.004, zz: 0.004}}
  panda:
    plant: {mass: 2.0, com: [0.0, 0.0, 0.05], inertia: {xx: 0.004, yy: 0.004, zz: 0.004}}
initial:
  base: {position: [0.0, 0.0, 0.0], rpy_deg: [0.0, 0.0, 0.0]}
  joints_deg:
    ur5: [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
    panda: [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]
trajectory:
  kind: quintic
  duration: 10.0
  base: hold
  goals:
    ur5: {tip: [0.93117, 0.66386, -0.55126], rpy_deg: [90.0, 10.0, -90.0]}
    panda: {tip: [1.13882, -0.12873, -0.42291], rpy_deg: [-102.7121, 49.6586, 74.7543]}
disturbances:
  - dofs: [base_x, base_y, base_z, base_rx, base_ry, base_rz]
    frame: base
    sines:
      - {amplitude: 0.2, omega: 1.5707963267948966}
      - {amplitude: 0.2, omega: 6.283185307179586}
  - dofs: [ur5_shoulder_pan_joint, ur5_shoulder_lift_joint, ur5_elbow_joint, ur5_wrist_1_joint, ur5_wrist_2_joint,
           ur5_wrist_3_joint, panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
           panda_joint7]
    sines:
      - {amplitude: 0.05, omega: 7.853981633974483}
      - {amplitude: 0.05, omega: 1.2566370614359172}
simulation: {duration: 10.0, integrator: rk4, max_step: 0.001, max_error: 1.0}
controllers:
  ctc:
    type: ctc
    period: 0.001
    kp: {per_inertia: 400.0}
    kd: {per_inertia: 40.0}
  ctc_smc:
    type: ctc_smc
    period: 0.001
    lambda: 5.0
    gain: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    boundary_layer: 0.05
  tde_smc:
    type: tde_smc
    period: 0.001
    h_bar: {per_inertia: 0.05}
    lambda: 5.0
    gain: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    boundary_layer: 0.05
