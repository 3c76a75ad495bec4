# A hold on the branched robot (tests only): payload on a named tip, a prismatic finger, DOFs named by the file.
name: branched_hold
robot: robots/branched_spatial.yaml
initial:
  base: {position: [0.0, 0.0, 0.0]}
  joints_deg: {hand: [10.0, 20.0, 0.0, 5.0, 0.0], probe: [0.0, 0.0]}
trajectory:
  kind: quintic
  duration: 1.0
  base: hold
  goals:
    hand: {joints_deg: [20.0, 30.0, 10.0, 10.0, 0.0]}
payload:
  left_tip: {plant: {mass: 0.2}}
simulation: {duration: 0.2, integrator: rk4, max_step: 0.001}
controllers:
  ctc: {type: ctc, period: 0.001, kp: 1.0, kd: 0.1}
