# Benchmark robot: a spatial free-flyer with two 7-link redundant arms mounted on opposite sides of the base.
name: spatial_two_7link
description: Spatial base with two 7-link arms (bench/bench_dynamics.py)
base:
  kind: spatial
  mass: 800.0
  inertia: {xx: 120.0, yy: 140.0, zz: 100.0, xy: 2.0, xz: -1.5, yz: 0.8}
arms:
  left:
    mount: {position: [0.0, 0.6, 0.0], rpy_deg: [-90.0, 0.0, 0.0]}
    links: &arm7
      - {alpha_deg: 0, a: 0.0, d: 0.2, mass: 6.0, inertia: {xx: 0.05, yy: 0.05, zz: 0.04}, com: [0.0, 0.0, -0.05]}
      - {alpha_deg: -90, a: 0.0, d: 0.0, mass: 6.0, inertia: {xx: 0.06, yy: 0.05, zz: 0.05}, com: [0.0, -0.1, 0.0]}
      - {alpha_deg: 90, a: 0.0, d: 0.5, mass: 5.0, inertia: {xx: 0.12, yy: 0.12, zz: 0.02}, com: [0.0, 0.0, -0.2]}
      - {alpha_deg: -90, a: 0.05, d: 0.0, mass: 4.0, inertia: {xx: 0.03, yy: 0.03, zz: 0.02}, com: [0.0, -0.05, 0.0]}
      - {alpha_deg: 90, a: -0.05, d: 0.45, mass: 3.0, inertia: {xx: 0.08, yy: 0.08, zz: 0.01}, com: [0.0, 0.0, -0.18]}
      - {alpha_deg: -90, a: 0.0, d: 0.0, mass: 2.0, inertia: {xx: 0.01, yy: 0.01, zz: 0.01}, com: [0.0, 0.0, 0.02]}
      - {alpha_deg: 90, a: 0.0, d: 0.1, mass: 1.5, inertia: {xx: 0.005, yy: 0.005, zz: 0.004}, com: [0.0, 0.0, 0.04]}
    tip: {d: 0.12}
  right:
    mount: {position: [0.0, -0.6, 0.0], rpy_deg: [90.0, 0.0, 0.0]}
    links: *arm7
    tip: {d: 0.12}
