# The dual-arm planar space robot of Zhang et al., Fig. 7, Tables 2-3.
# Convention (docs/paper.md, "The robot"): each arm's DH frame 0 sits at the base CoM,
# rotated by the mount direction (+45 deg arm1, -45 deg arm2), so a0 = |b0| = 0.7071 m ends exactly at the
# mount point b0 = (0.5, +-0.5) of Table 3. Only Iz is given by the paper; xx = yy default to Iz/2 and do
# not enter planar dynamics.
name: paper_dual_arm
description: Zhang et al. dual-arm free-flying space robot (planar)
base:
  kind: planar
  mass: 400.0
  inertia: {zz: 40.0}
arms:
  arm1:
    mount: {rpy_deg: [0.0, 0.0, 45.0]}
    links:
      - {a: 0.7071, mass: 15.0, inertia: {zz: 1.5}, com: [0.4, 0.0, 0.0]}
      - {a: 0.8, mass: 15.0, inertia: {zz: 1.5}, com: [0.4, 0.0, 0.0]}
      - {a: 0.8, mass: 10.0, inertia: {zz: 1.0}, com: [0.3, 0.0, 0.0]}
    tip: {a: 0.6}
  arm2:
    mount: {rpy_deg: [0.0, 0.0, -45.0]}
    links:
      - {a: 0.7071, mass: 15.0, inertia: {zz: 1.5}, com: [0.4, 0.0, 0.0]}
      - {a: 0.8, mass: 15.0, inertia: {zz: 1.5}, com: [0.4, 0.0, 0.0]}
      - {a: 0.8, mass: 10.0, inertia: {zz: 1.0}, com: [0.3, 0.0, 0.0]}
    tip: {a: 0.6}
