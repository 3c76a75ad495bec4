# A spatial free-flyer with three arms of different lengths and link counts (beyond the paper):
# a 7-link redundant arm and a 6-link arm side by side on the +x face of a 1.2 m cube, a 4-link arm on its +z face.
name: spatial_three_arm
description: Spatial base with 7-, 6- and 4-link arms, for capture studies
base:
  kind: spatial
  mass: 800.0
  inertia: {xx: 120.0, yy: 140.0, zz: 100.0, xy: 2.0, xz: -1.5, yz: 0.8}
arms:
  left:
    mount: {position: [0.6, 0.4, 0.0], rpy_deg: [0.0, 90.0, 0.0]}
    links:
      - {alpha_deg: 0, a: 0.0, d: 0.2, mass: 6.0, inertia: {xx: 0.05, yy: 0.05, zz: 0.04}, com: [0.0, 0.0, -0.05]}
      - {alpha_deg: -90, a: 0.0, d: 0.0, mass: 6.0, inertia: {xx: 0.06, yy: 0.05, zz: 0.05}, com: [0.0, -0.1, 0.0]}
      - {alpha_deg: 90, a: 0.0, d: 0.5, mass: 5.0, inertia: {xx: 0.12, yy: 0.12, zz: 0.02}, com: [0.0, 0.0, -0.2]}
      - {alpha_deg: -90, a: 0.05, d: 0.0, mass: 4.0, inertia: {xx: 0.03, yy: 0.03, zz: 0.02}, com: [0.0, -0.05, 0.0]}
      - {alpha_deg: 90, a: -0.05, d: 0.45, mass: 3.0, inertia: {xx: 0.08, yy: 0.08, zz: 0.01}, com: [0.0, 0.0, -0.18]}
      - {alpha_deg: -90, a: 0.0, d: 0.0, mass: 2.0, inertia: {xx: 0.01, yy: 0.01, zz: 0.01}, com: [0.0, 0.0, 0.02]}
      - {alpha_deg: 90, a: 0.0, d: 0.1, offset_deg: 10, mass: 1.5, inertia: {xx: 0.005, yy: 0.005, zz: 0.004}, com: [0.0, 0.0, 0.04]}
    tip: {d: 0.12}
  right:
    mount: {position: [0.6, -0.4, 0.0], rpy_deg: [0.0, 90.0, 0.0]}
    links:
      - {alpha_deg: 0, a: 0.0, d: 0.15, mass: 8.0, inertia: {xx: 0.08, yy: 0.08, zz: 0.06}, com: [0.0, 0.0, -0.04]}
      - {alpha_deg: -90, a: 0.0, d: 0.0, offset_deg: -90, mass: 10.0, inertia: {xx: 0.04, yy: 0.5, zz: 0.5}, com: [0.35, 0.0, 0.0]}
      - {alpha_deg: 0, a: 0.7, d: 0.0, mass: 8.0, inertia: {xx: 0.03, yy: 0.35, zz: 0.35}, com: [0.3, 0.0, 0.0]}
      - {alpha_deg: -90, a: 0.0, d: 0.6, mass: 3.0, inertia: {xx: 0.02, yy: 0.02, zz: 0.01}, com: [0.0, 0.0, -0.1]}
      - {alpha_deg: 90, a: 0.0, d: 0.0, mass: 2.0, inertia: {xx: 0.01, yy: 0.01, zz: 0.008}, com: [0.0, 0.0, 0.0]}
      - {alpha_deg: -90, a: 0.0, d: 0.0, mass: 1.0, inertia: {xx: 0.004, yy: 0.004, zz: 0.003}, com: [0.0, 0.0, 0.03]}
    tip: {d: 0.15}
  short:
    mount: {position: [0.0, 0.0, 0.6], rpy_deg: [0.0, 0.0, 0.0]}
    links:
      - {alpha_deg: 0, a: 0.0, d: 0.1, mass: 4.0, inertia: {xx: 0.03, yy: 0.03, zz: 0.02}, com: [0.0, 0.0, 0.05]}
      - {alpha_deg: 90, a: 0.0, d: 0.0, mass: 4.0, inertia: {xx: 0.01, yy: 0.12, zz: 0.12}, com: [0.25, 0.0, 0.0]}
      - {alpha_deg: 0, a: 0.5, d: 0.0, mass: 3.0, inertia: {xx: 0.01, yy: 0.08, zz: 0.08}, com: [0.2, 0.0, 0.0]}
      - {alpha_deg: 0, a: 0.4, d: 0.0, mass: 1.5, inertia: {xx: 0.005, yy: 0.02, zz: 0.02}, com: [0.1, 0.0, 0.0]}
    tip: {a: 0.2}
