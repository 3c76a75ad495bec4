# A study of one's own, built on the paper's Case C (docs/study.md builds it step by step):
# - a heavier payload: the arms really carry 6 kg each, while the controllers' model believes 3 kg
#   (payload: plant and model, each combined exactly with the last link);
# - the Eq. 42 disturbances doubled (scale: 2.0 of the list Case C inherits, instead of a copy of it);
# - a fourth controller, the TDE-SMC at 2 ms, started from the 1 ms one (from:) with only its period changed.
name: heavy_payload
description: "Case C with a 6 kg payload the model takes for 3 kg, doubled disturbances, and the TDE-SMC also at 2 ms"
extends: ../paper/case_c.yaml
payload:
  arm1:
    plant: {mass: 6.0, com: [-0.3, 0.0, 0.0], inertia: {zz: 0.6}}   # CoM in the end-effector frame
    model: {mass: 3.0, com: [-0.3, 0.0, 0.0], inertia: {zz: 0.3}}
  arm2:
    plant: {mass: 6.0, com: [-0.3, 0.0, 0.0], inertia: {zz: 0.6}}
    model: {mass: 3.0, com: [-0.3, 0.0, 0.0], inertia: {zz: 0.3}}
disturbances: {scale: 2.0}
controllers:
  tde_smc_2ms: {from: tde_smc, period: 0.002}
