# Case A (Zhang et al., Section 4.1): the nominal model, no disturbance, no uncertainty.
# Numbers decoded in docs/paper.md; every choice the paper leaves open is marked CHOICE.
name: case_a
description: "Case A: nominal model (Section 4.1)"
robot: ../robots/paper_dual_arm.yaml
initial:
  base: {position: [0.8, 1.5], yaw_deg: -15.0}      # r0 = (0.8, 1.5) m, theta0 = -15 deg, at rest
  joints_deg: {arm1: [30.0, -120.0, 45.0], arm2: [0.0, 120.0, -75.0]}   # Table 2
trajectory:
  kind: quintic            # fifth-order polynomial, rest to rest, joint space (Fig. 8)
  duration: 10.0           # t_f = 10 s
  base: hold               # station keeping
  goals:                   # grasp targets Tip-1, Tip-2 (absolute EE attitudes); IK keeps the elbow sign
    arm1: {tip: [3.2, 1.4], attitude_deg: -60.0}
    arm2: {tip: [3.04471, 0.82044], attitude_deg: 30.0}
simulation:
  duration: 10.0
  integrator: rk4
  max_step: 0.001          # CHOICE: RK4 steps of at most 1 ms (F held within each control period). The
                           # free-floating plant has no stiffness: the RMS errors change by < 1e-8
                           # relative down to 62.5 us steps (tests/test_simulate.py).
  max_error: 1.0           # a run whose |q_d - q| exceeds 1 m or 1 rad is reported as diverged
controllers:
  ctc:
    type: ctc
    # CHOICE: 0.25 ms. The paper's gains are force-level (F = H qdd_d + C + KP e + KD de); with them a 1 ms
    # zero-order-held CTC diverges (max eig of delta H^-1 KD ~ 3.7): see case_a_ctc_1ms.yaml.
    period: 0.00025
    kp: [1.5e6, 1.6e6, 8.0e6, 8.0e4, 4.0e4, 1.0e4, 8.0e4, 4.0e4, 1.0e4]
    kd: [5.0e5, 5.0e5, 1.5e5, 2500.0, 1000.0, 550.0, 2500.0, 1000.0, 550.0]
  ctc_smc:
    type: ctc_smc
    period: 0.001          # CHOICE: the paper's controller rate (Section 4.1). 0.25 ms was considered
                           # as for the CTC, but only the CTC's K_D destabilises a 1 ms hold; at 0.25 ms the
                           # Case B and C errors agree to 3 digits and Case A's are 4x smaller (measured).
    lambda: 5.0            # CHOICE: Lambda never given; 5 I (docs/paper.md)
    gain: [0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]   # CHOICE: Case B's G, Case A's is not given
    boundary_layer: 0.05   # CHOICE: psi never given; 0.05 on every DOF
    switching: sat         # Eq. 35
  tde_smc:
    type: tde_smc
    period: 0.001          # delta = 1 ms (Section 4.1)
    h_bar: [10.0, 10.0, 20.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # CHOICE: the paper lists 10 entries for 9 DOF
    lambda: 5.0            # "the same as the CTC-based SMC"
    gain: [0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]   # CHOICE: the paper's TDE G has 4 entries
    boundary_layer: 0.05
    switching: sat
