# A spatial free-flyer whose arms use the per-link joint field: prismatic joints and revolute joints about
# axes other than z (tests only: spacectl's dynamics against Pinocchio beyond the paper's DH joints).
name: spatial_joints
base:
  kind: spatial
  mass: 300.0
  inertia: {xx: 40.0, yy: 50.0, zz: 45.0, xy: 1.0, xz: -0.5, yz: 0.3}
arms:
  slider:
    mount: {position: [0.5, 0.2, 0.1], rpy_deg: [10.0, 80.0, -5.0]}
    links:
      - {d: 0.2, joint: {type: prismatic, axis: [0.0, 0.0, 1.0]}, mass: 5.0, inertia: {xx: 0.05, yy: 0.06, zz: 0.04}, com: [0.01, 0.0, -0.05]}
      - {alpha_deg: -90, joint: {type: revolute, axis: [1.0, 0.0, 0.0]}, mass: 4.0, inertia: {xx: 0.06, yy: 0.05, zz: 0.05, xy: 0.004}, com: [0.0, -0.1, 0.02]}
      - {alpha_deg: 90, a: 0.3, joint: {type: prismatic, axis: [1.0, 2.0, -0.5]}, mass: 3.0, inertia: {xx: 0.02, yy: 0.03, zz: 0.02}, com: [0.1, 0.0, 0.0]}
      - {alpha_deg: 30, a: 0.1, d: 0.05, offset_deg: 20, joint: {axis: [0.3, -0.4, 0.866]}, mass: 2.0, inertia: {xx: 0.01, yy: 0.012, zz: 0.009}, com: [0.05, 0.02, 0.01]}
    tip: {d: 0.1}
  wrist:
    mount: {position: [-0.4, 0.0, 0.3], rpy_deg: [0.0, -90.0, 30.0]}
    links:
      - {d: 0.1, joint: {type: revolute, axis: [0.0, 1.0, 0.0]}, mass: 3.0, inertia: {xx: 0.03, yy: 0.03, zz: 0.02}, com: [0.0, 0.05, 0.05]}
      - {alpha_deg: 90, a: 0.2, mass: 2.0, inertia: {xx: 0.01, yy: 0.02, zz: 0.02}, com: [0.1, 0.0, 0.0]}
      - {a: 0.25, joint: {type: prismatic, axis: [0.0, 1.0, 0.0]}, mass: 1.0, inertia: {xx: 0.004, yy: 0.005, zz: 0.004}, com: [0.0, 0.03, 0.0]}
    tip: {a: 0.1}
