# A spatial free-flyer with a kinematic tree (tests only): an arm placed by origins (rpy, rpy_deg and an exact
# matrix) whose wrist branches into two fingers, one of them prismatic, with a tip on each finger; joints
# about axes other than z; and a DH arm with a named joint beside it.
name: branched_spatial
base:
  kind: spatial
  mass: 250.0
  inertia: {xx: 30.0, yy: 35.0, zz: 28.0, xy: 0.8, xz: -0.4, yz: 0.2}
arms:
  hand:
    mount: {origin: {xyz: [0.45, 0.1, 0.2], rpy: [0.3, -0.2, 0.5]}}
    links:
      - name: shoulder
        origin: {xyz: [0.0, 0.0, 0.1]}
        joint: {axis: [0.0, 1.0, 0.0]}
        mass: 6.0
        inertia: {xx: 0.08, yy: 0.07, zz: 0.05, xy: 0.003}
        com: [0.02, 0.0, 0.1]
      - name: elbow
        origin: {xyz: [0.05, 0.0, 0.35], rpy_deg: [0.0, 30.0, 10.0]}
        joint: {axis: [1.0, 0.0, 1.0]}
        mass: 4.0
        inertia: {xx: 0.05, yy: 0.06, zz: 0.03, yz: -0.002}
        com: [0.0, 0.01, 0.15]
      - name: wrist
        origin: {xyz: [0.0, 0.02, 0.3], matrix: [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]}
        mass: 1.5
        inertia: {xx: 0.004, yy: 0.005, zz: 0.003}
        com: [0.0, 0.0, 0.04]
      - name: finger_left
        parent: wrist
        origin: {xyz: [0.03, 0.0, 0.08], rpy: [0.0, 0.4, 0.0]}
        joint: {axis: [0.0, 1.0, 0.0]}
        mass: 0.3
        inertia: {xx: 0.0004, yy: 0.0005, zz: 0.0002}
        com: [0.0, 0.0, 0.03]
      - name: finger_right
        parent: wrist
        origin: {xyz: [-0.03, 0.0, 0.08], rpy: [0.0, -0.4, 0.0]}
        joint: {type: prismatic, axis: [1.0, 0.0, 0.2]}
        mass: 0.35
        inertia: {xx: 0.0005, yy: 0.0004, zz: 0.0002, xz: 0.00001}
        com: [0.0, 0.01, 0.03]
    tips:
      left_tip: {link: finger_left, origin: {xyz: [0.0, 0.0, 0.06]}}
      right_tip: {link: finger_right, origin: {xyz: [0.0, 0.0, 0.06], rpy_deg: [0.0, 0.0, 90.0]}}
  probe:
    mount: {position: [-0.4, 0.0, 0.1], rpy_deg: [0.0, -90.0, 30.0]}
    links:
      - {name: probe_yaw, d: 0.1, mass: 3.0, inertia: {xx: 0.03, yy: 0.03, zz: 0.02}, com: [0.0, 0.05, 0.05]}
      - {alpha_deg: 90, a: 0.2, joint: {type: prismatic, axis: [0.0, 1.0, 0.0]}, mass: 2.0, inertia: {xx: 0.01, yy: 0.02, zz: 0.02}, com: [0.1, 0.0, 0.0]}
    tip: {a: 0.1}
