# Case C (Section 4.3): Case B plus an unknown payload. The paper gives the true link 3 of each arm as
# m = 13 kg and Iz = 1.3 kg m^2 where the controllers keep the nominal 10 kg and 1.0 kg m^2: a 3 kg body
# of 0.3 kg m^2 about its own CoM, held at link 3's CoM, 0.3 m short of the tip (CHOICE: the paper does
# not say where; there the combined link keeps its 0.3 m CoM offset and exactly the paper's m and Iz).
# The payload is in the true plant only: the controllers' model (model:) has none.
name: case_c
description: "Case C: Eq. 42 disturbances and a 3 kg payload unknown to the controllers (Section 4.3)"
extends: case_b.yaml
payload:
  arm1:
    plant: {mass: 3.0, com: [-0.3, 0.0, 0.0], inertia: {zz: 0.3}}   # CoM in the end-effector frame
  arm2:
    plant: {mass: 3.0, com: [-0.3, 0.0, 0.0], inertia: {zz: 0.3}}
