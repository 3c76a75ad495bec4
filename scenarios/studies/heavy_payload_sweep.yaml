# The heavy-payload study as a sweep: how the two TDE-SMCs (1 and 2 ms) fare as the true payload of each
# arm grows, the controllers' model still believing 3 kg (docs/study.md, last steps).
name: heavy_payload_mass
description: "heavy_payload with the true payload of each arm at 3, 6 and 9 kg (a 3 x 3 grid)"
scenario: heavy_payload.yaml
controllers: [tde_smc, tde_smc_2ms]
store: metrics
grid:
  payload.arm1.plant.mass: [3.0, 6.0, 9.0]
  payload.arm2.plant.mass: [3.0, 6.0, 9.0]
