# Case D (Section 4.4): the TDE-based SMC on the Case C plant with delta = 0.5, 1, 2 and 4 ms.
# A controller set to null in an extending file is removed; from: starts a controller from another's
# settings (here Case C's tde_smc, as it stood before its removal) and overrides the fields given.
name: case_d
description: "Case D: TDE-based SMC with time delays of 0.5, 1, 2, 4 ms on the Case C plant (Section 4.4)"
extends: case_c.yaml
controllers:
  ctc: null
  ctc_smc: null
  tde_smc: null
  tde_smc_0p5ms: {from: tde_smc, period: 0.0005}
  tde_smc_1ms: {from: tde_smc, period: 0.001}
  tde_smc_2ms: {from: tde_smc, period: 0.002}
  tde_smc_4ms: {from: tde_smc, period: 0.004}
