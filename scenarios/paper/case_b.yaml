# Case B (Section 4.2): Case A plus the disturbances of Eq. 42, entering as H qdd + C + f_D = F (Eq. 28).
name: case_b
description: "Case B: Eq. 42 disturbances (Section 4.2)"
extends: case_a.yaml
disturbances:
  - dofs: [base_x, base_y, base_yaw]   # f_DBx = f_DBy = tau_DBz = 0.2 (sin(0.5 pi t) + sin(2 pi t))
    frame: base                        # in the base frame, rotated by theta0 into the inertial frame
    sines:
      - {amplitude: 0.2, omega: 1.5707963267948966}
      - {amplitude: 0.2, omega: 6.283185307179586}
  - dofs: [arm1_j1, arm1_j2, arm1_j3, arm2_j1, arm2_j2, arm2_j3]   # 0.05 (sin(2.5 pi t) + sin(0.4 pi t))
    sines:
      - {amplitude: 0.05, omega: 7.853981633974483}
      - {amplitude: 0.05, omega: 1.2566370614359172}
