# Case D (Section 4.4) as a sweep: the TDE-based SMC on the Case C plant (a 3 kg payload on link 3 of
# each arm, unknown to the controller) with the sampling period delta = 0.5, 1, 2 and 4 ms.
# scenarios/paper/case_d.yaml writes the same four runs out by hand, as four controllers.
name: case_d_delta
description: "Case D: the TDE-SMC on the Case C plant, delta = 0.5, 1, 2, 4 ms"
scenario: ../paper/case_c.yaml
controllers: [tde_smc]
store: full                   # four runs: keep their time series
grid:
  controllers.tde_smc.period: [0.0005, 0.001, 0.002, 0.004]
