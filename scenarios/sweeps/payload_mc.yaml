# Monte Carlo over the payload: the true mass of link 3 of each arm, payload included, drawn uniformly in
# 10-16 kg (the nominal link is 10 kg; the paper's Case C uses 13 kg), independently for the two arms,
# 200 draws, for the three controllers, on Case C (its Eq. 42 disturbances). The controllers keep the
# nominal model. What is drawn is the mass of Case C's payload, 0-6 kg, held at the link's CoM.
# CHOICE: the payload's inertia stays Case C's (0.3 kg m^2, so link 3 plus payload keeps zz = 1.3 kg m^2)
# and the combined CoM the link's; only the mass is drawn.
name: payload_mc
description: "Payload Monte Carlo: link-3 mass of both arms ~ U(10, 16) kg (Case C payload ~ U(0, 6) kg), three controllers"
scenario: ../paper/case_c.yaml
controllers: [ctc, ctc_smc, tde_smc]
store: metrics                # 600 runs: metrics, provenance and the resolved scenario, no time series
samples: 200
seed: 2026
draws:
  payload.arm1.plant.mass: {uniform: [0.0, 6.0]}
  payload.arm2.plant.mass: {uniform: [0.0, 6.0]}
