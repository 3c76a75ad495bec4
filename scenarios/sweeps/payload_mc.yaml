# Monte Carlo over the payload: the true mass of link 3 of each arm drawn uniformly in 10-16 kg (the
# nominal link is 10 kg; the paper's Case C uses 13 kg), independently for the two arms, 200 draws, for
# the three controllers, on Case C (its Eq. 42 disturbances). The controllers keep the nominal model.
# CHOICE: the link's inertia stays Case C's (zz = 1.3 kg m^2) and its CoM the robot file's; only the
# mass is drawn.
name: payload_mc
description: "Payload Monte Carlo: link-3 mass of both arms ~ U(10, 16) kg, Case C plant, three controllers"
scenario: ../paper/case_c.yaml
controllers: [ctc, ctc_smc, tde_smc]
store: metrics                # 600 runs: metrics, provenance and the resolved scenario, no time series
samples: 200
seed: 2026
draws:
  plant.links.arm1.3.mass: {uniform: [10.0, 16.0]}
  plant.links.arm2.3.mass: {uniform: [10.0, 16.0]}
