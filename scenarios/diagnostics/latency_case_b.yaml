# DIAGNOSTIC, not the paper's set-up: a hypothesis fitted to the paper's numbers.
# The paper's SMC rows of Table 4 (TDE-SMC in Cases A-C, CTC-SMC in Case A) form a common floor, about
# 1e-3 rad on the arm joints and about 100x our Case B errors (scenarios/paper/case_b.yaml). No choice of
# Lambda, psi, G, sampling period, integrator, TDE acceleration estimate, units (degrees) or RMS formula
# reproduces that floor; an offset of about 9 ms between the reference the controllers track and the
# reference the error is measured against does. This file adds only that offset: the controllers receive
# q_d(t - tau), a planner-to-controller delay, while the error e (Eq. 43) stays against q_d(t). Everything
# else is the paper case. It does not explain the paper's CTC rows (CTC removed here), nor its larger
# CTC-SMC rows of Cases B and C.
name: latency_case_b
description: "DIAGNOSTIC: Case B with a 9 ms reference latency (a hypothesis fitted to Table 4, not the paper's set-up)"
extends: ../paper/case_b.yaml
trajectory:
  reference_latency: 0.009   # tau (s), fitted: see the comment above
controllers:
  ctc: null
