# The paper's CTC gains at delta = 1 ms (the paper's controller rate): the zero-order hold destabilises
# the loop (max eigenvalue of delta H^-1 KD ~ 3.7 > 2). spacectl must report this run as diverged.
name: case_a_ctc_1ms
description: "Case A with the CTC sampled at 1 ms: expected to diverge"
extends: case_a.yaml
controllers:
  ctc: {period: 0.001}
  ctc_smc: null
  tde_smc: null
