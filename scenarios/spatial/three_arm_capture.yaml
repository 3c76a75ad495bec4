# Beyond the paper: a spatial free-flyer with a 7-, a 6- and a 4-link arm (../robots/spatial_three_arm.yaml)
# grasps three points of a target while the base keeps station, under the paper's three controllers,
# Eq. 42-like disturbances on all six base DOFs and every joint, and a 30 % heavier last link on each arm.
#
# Gain rule (not tuned to any result), written as gains relative to the inertia ({per_inertia: k}: k times
# H_ii, the diagonal of the controllers' H at the initial state, resolved when the scenario is loaded;
# spacectl show prints the numbers): force-level CTC gains KP = 400 s^-2 H_ii, KD = 40 s^-1 H_ii
# (omega_n = 20 rad/s, zeta = 1), and the TDE's Hbar = 0.05 H_ii, which puts the spectral radius of
# H^-1 Hbar - E at 0.978 (the paper's own Hbar gives 0.982 on its robot).
# All controllers sample at 1 ms: delta H^-1 KD ~ 0.04, far from the ZOH limit.
name: three_arm_capture
description: "Spatial three-arm capture with disturbances and payload (beyond the paper)"
robot: ../robots/spatial_three_arm.yaml
plant:
  links:
    left.7: {mass: 1.95, inertia: {xx: 0.0065, yy: 0.0065, zz: 0.0052}}
    right.6: {mass: 1.3, inertia: {xx: 0.0052, yy: 0.0052, zz: 0.0039}}
    short.4: {mass: 1.95, inertia: {xx: 0.0065, yy: 0.026, zz: 0.026}}
initial:
  base: {position: [0.0, 0.0, 0.0], rpy_deg: [0.0, 0.0, 10.0]}
  joints_deg:
    left: [0.0, -30.0, 0.0, 60.0, 0.0, 40.0, 0.0]
    right: [0.0, -20.0, 40.0, 0.0, 30.0, 0.0]
    short: [0.0, 30.0, -60.0, 30.0]
trajectory:
  kind: quintic
  duration: 10.0
  base: hold
  goals:
    left: {tip: [1.59489, 0.79927, -0.01053], rpy_deg: [146.8773, 21.3745, 165.5393]}
    right: {tip: [1.08741, -0.27862, -0.27034], rpy_deg: [164.6474, 38.2752, -1.4098]}
    short: {tip: [0.74978, 0.525, 0.86707]}     # a 4-joint arm: position only
disturbances:
  - dofs: [base_x, base_y, base_z, base_rx, base_ry, base_rz]
    frame: base
    sines:
      - {amplitude: 0.2, omega: 1.5707963267948966}
      - {amplitude: 0.2, omega: 6.283185307179586}
  - dofs: [left_j1, left_j2, left_j3, left_j4, left_j5, left_j6, left_j7, right_j1, right_j2, right_j3,
           right_j4, right_j5, right_j6, short_j1, short_j2, short_j3, short_j4]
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
    gain: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3,
           0.3, 0.3, 0.3, 0.3]
    boundary_layer: 0.05
  tde_smc:
    type: tde_smc
    period: 0.001
    h_bar: {per_inertia: 0.05}
    lambda: 5.0
    gain: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3,
           0.3, 0.3, 0.3, 0.3]
    boundary_layer: 0.05
