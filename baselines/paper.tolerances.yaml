# Tolerances of baselines/paper.json (spacectl baseline --tolerances; make baseline copies them in, with
# the why). A value passes when |now - baseline| <= atol + rtol |baseline|; the most specific setting wins
# (defaults < metrics.<m> < dofs.<d> < runs.<r> < runs.<r>.metrics.<m> < runs.<r>.dofs.<d>).
#
# Measured on the paper runs (Cases A-D, the 1 ms CTC; 14 runs, 509 values), max relative / absolute change
# of every indicator against a first run (.venv/bin/python baselines/measure_variation.py /tmp/variation --clone):
#   rerun, -j 1 vs -j 2, a fresh clone + venv + numba cache,
#   generic-CPU machine code (NUMBA_CPU_NAME=generic) ........ 0 (bit-identical)
#   initial state +1 ulp: rms_error 1.0e-7 rel (at 4.8e-12, i.e. 6.9e-17 abs), rms_input 2.1e-13,
#                         peak_error 3.3e-10, final_error 1.8e-9 (2.2e-16 abs), momentum_drift 1.2e-13 abs
#   masses, inertias +1 ulp: rms_error 4.0e-10 rel (3.4e-17 abs), rms_input 2.6e-14, peak_error 8.5e-12,
#                         final_error 9.1e-11, momentum_drift 6.6e-14 abs
#   the 1 ms CTC diverged at t = 0.033 s in every variant.
why: >-
  Measured on the paper runs (14 runs, 509 values). Reruns, -j 1 vs -j 2, a second fresh clone with a fresh
  venv and numba cache, and generic-CPU machine code all gave bit-identical metrics (max relative change 0).
  Round-off-level perturbations stand in for another machine's libm and compiler: a 1-ulp initial state and
  1-ulp masses and inertias moved well-resolved values by at most 1.8e-9 relative (final_error; rms_input
  2.1e-13, peak_error 3.3e-10), the values at round-off level (Case A's exact-model CTC errors, 4.8e-12 to
  6e-10) by at most 6.9e-17 absolute (1.0e-7 relative), and the momentum drift, itself round-off (1e-14 to
  5.5e-13), by up to 1.2e-13 absolute. Hence rtol 1e-6: 500 times the worst relative change seen, 1000 times
  finer than the paper's three significant digits. atol 1e-12: an absolute floor for the round-off-level
  CTC errors, 10^4 above their noise and 5 times below the smallest of them, so an order-of-magnitude change
  still fails. momentum_drift atol 1e-10: it only has to stay at round-off level (momenta are ~10 kg m/s).
  time_atol 0.01 s (ten 1 ms samples): the 1 ms CTC diverged at 0.033 s in every variant.
rtol: 1.0e-6
atol: 1.0e-12
time_atol: 0.01
metrics:
  momentum_drift: {atol: 1.0e-10}
