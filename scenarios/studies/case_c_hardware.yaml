# The paper's Case C on hardware-like sensors and actuators (docs/scenarios.md, "Sensors and actuators").
# The sizes are typical, not the paper's (it has none), and each is a stated assumption:
# - joints: 17-bit encoders (131072 counts per revolution, 4.8e-5 rad per count), velocity by backward
#   difference of the quantised angle, low-passed at 100 Hz;
# - the base: its position from a relative-navigation camera, 1 mm of noise, its yaw from a star tracker,
#   5e-5 rad (about 10 arcsec) of noise; the readings reach the controller one 1 ms period late;
# - actuators: a 2 ms torque lag (a current loop of about 80 Hz), saturation well above the disturbance a
#   rest hold must cancel (0.47 N on the base, 0.1 N m on the joints), the output applied 1 ms after its
#   sample (one period of the SMC laws, four of the CTC's 0.25 ms).
name: case_c_hardware
description: "Case C with encoder quantisation, base-sensor noise, filtered difference velocity, actuator lag, saturation and delays"
extends: ../paper/case_c.yaml
sensors:
  q_noise: {base_x: 1.0e-3, base_y: 1.0e-3, base_yaw: 5.0e-5}   # m, m, rad (std)
  seed: 1
  counts_per_rev: {arm1: 131072, arm2: 131072}
  velocity: difference
  velocity_filter_hz: 100.0
  delay: 0.001
actuators:
  f_max: {base_x: 5.0, base_y: 5.0, base_yaw: 5.0, arm1: 2.0, arm2: 2.0}   # N, N, N m, N m
  tau: 0.002
  delay: 0.001
