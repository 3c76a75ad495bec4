# A planar free-flyer with a prismatic joint sliding in the plane between two revolute ones (tests only).
name: planar_prismatic
base:
  kind: planar
  mass: 200.0
  inertia: {zz: 30.0}
arms:
  arm:
    mount: {position: [0.5, 0.0, 0.0]}
    links:
      - {mass: 8.0, inertia: {zz: 0.5}, com: [0.3, 0.0, 0.0]}
      - {a: 0.6, joint: {type: prismatic, axis: [1.0, 1.0, 0.0]}, mass: 5.0, inertia: {zz: 0.2}, com: [0.2, 0.05, 0.0]}
      - {a: 0.4, mass: 3.0, inertia: {zz: 0.1}, com: [0.15, 0.0, 0.0]}
    tip: {a: 0.2}
