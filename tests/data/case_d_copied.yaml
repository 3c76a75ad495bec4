# Test fixture: Case D as it was written before controllers could say from: (every setting copied by a YAML
# anchor). It must resolve to the same document as scenarios/paper/case_d.yaml (tests/test_scenario_reuse.py).
# Case D (Section 4.4): the TDE-based SMC on the Case C plant with delta = 0.5, 1, 2 and 4 ms.
# A controller set to null in an extending file is removed.
name: case_d
description: "Case D: TDE-based SMC with time delays of 0.5, 1, 2, 4 ms on the Case C plant (Section 4.4)"
extends: ../../scenarios/paper/case_c.yaml
controllers:
  ctc: null
  ctc_smc: null
  tde_smc: null
  tde_smc_0p5ms: &tde
    type: tde_smc
    period: 0.0005
    h_bar: [10.0, 10.0, 20.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    lambda: 5.0
    gain: [0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    boundary_layer: 0.05
    switching: sat
  tde_smc_1ms: {<<: *tde, period: 0.001}
  tde_smc_2ms: {<<: *tde, period: 0.002}
  tde_smc_4ms: {<<: *tde, period: 0.004}
