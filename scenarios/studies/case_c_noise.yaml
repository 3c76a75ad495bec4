# The noise study (docs/hardware-study.md): Case C through realistic sensors (case_c_sensors.yaml), every
# noise std scaled by sensors.noise_scale from 0 (quantisation and the difference velocity only) through 1
# (the sensors as stated) to 1000, where every controller has diverged; TDE-SMC against CTC-SMC (each at 0.5,
# 1 and 2 ms) and CTC (0.125 and 0.25 ms). make report runs it (a few minutes on 2 cores) and writes
# reports/case_c_noise.md: where each controller's RMS error doubles and its chattering, from the stored runs.
name: case_c_noise
description: "Case C through realistic sensors, every noise std scaled from 0 to 1000"
scenario: case_c_sensors.yaml
store: metrics
grid:
  sensors.noise_scale: [0.0, 0.0001, 0.0003, 0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0]
