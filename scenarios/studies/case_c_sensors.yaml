# The paper's Case C read through sensors of realistic size (docs/hardware-study.md; the noise study
# scenarios/studies/case_c_noise.yaml sweeps sensors.noise_scale over it). The paper has no sensors: each
# figure below is a stated assumption, named by the class of sensor it is typical of:
# - joints: a 17-bit single-turn absolute optical encoder (the class of robot-joint encoders with a serial
#   absolute interface), 2^17 = 131072 counts per revolution, 4.79e-5 rad (9.9 arcsec) per count; its error
#   is the quantisation alone (an absolute reading repeats to the count: no noise added on the joints);
# - velocity: as a servo drive obtains it, the backward difference of the quantised angle over the
#   sampling period, through a first-order low-pass at 100 Hz (a decade above the CTC's ~9 Hz bandwidth);
# - base position: a close-range relative-navigation sensor (a rendezvous-and-docking camera or flash lidar
#   at a few metres), 1 mm (1 sigma) on x and y;
# - base attitude: a star tracker of the 10 arcsec (1 sigma) class, 4.85e-5 rad on the yaw;
# - their rate: both update at about 10 Hz and reach the controller through a navigation filter that
#   propagates them with the IMU at the control rate, so the noise is band-limited at 10 Hz
#   (noise_bandwidth_hz: white noise through a first-order low-pass, its std kept);
# - no delays and no actuator limits: the study isolates the sensors (case_c_hardware.yaml adds both; a
#   delay must be whole periods of every controller, and 1 ms is not one of a 2 ms controller's).
# Controllers: the SMCs at 0.5, 1 (the paper's) and 2 ms; the CTC at its 0.25 ms (case_a.yaml's CHOICE)
# and 0.125 ms, not slower: with these sensors and no noise at all, the CTC at 0.5 ms diverges (at t = 7.5 s,
# tests/test_noise_study.py), as Case A's CTC does at 1 ms (../paper/case_a_ctc_1ms.yaml).
name: case_c_sensors
description: "Case C read through a 17-bit joint encoder, a relative-navigation sensor and a star tracker"
extends: ../paper/case_c.yaml
sensors:
  q_noise: {base_x: 1.0e-3, base_y: 1.0e-3, base_yaw: 4.85e-5}   # m, m, rad (1 sigma)
  noise_bandwidth_hz: 10.0        # Hz: the navigation sensors' update rate
  seed: 1
  counts_per_rev: {arm1: 131072, arm2: 131072}   # 17 bits
  velocity: difference
  velocity_filter_hz: 100.0       # Hz
controllers:
  ctc_0.125ms: {from: ctc, period: 0.000125}
  ctc_smc_0.5ms: {from: ctc_smc, period: 0.0005}
  ctc_smc_2ms: {from: ctc_smc, period: 0.002}
  tde_smc_0.5ms: {from: tde_smc, period: 0.0005}
  tde_smc_2ms: {from: tde_smc, period: 0.002}
