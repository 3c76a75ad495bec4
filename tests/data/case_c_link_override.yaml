# Test fixture: Case C as it was written before payload: existed (link 3 overridden by hand). It must give
# the same metrics as scenarios/paper/case_c.yaml (tests/test_payload.py).
# Case C (Section 4.3): Case B plus an unknown payload: the true link 3 of each arm has m = 13 kg and
# Iz = 1.3 kg m^2; the controllers keep the nominal 10 kg, 1.0 kg m^2.
name: case_c
description: "Case C: Eq. 42 disturbances and a 3 kg payload unknown to the controllers (Section 4.3)"
extends: ../../scenarios/paper/case_b.yaml
plant:
  links:
    arm1.3: {mass: 13.0, inertia: {zz: 1.3}}   # CHOICE: CoM offset unchanged (0.3 m)
    arm2.3: {mass: 13.0, inertia: {zz: 1.3}}
