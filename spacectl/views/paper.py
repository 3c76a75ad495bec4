"""The paper's published numbers, for putting beside ours: Table 4 (RMS errors, m and rad) and the legible
row of Table 5 (RMS inputs, N and N m), as decoded in ``docs/paper.md``.

Keys are (case, spacectl controller name); values follow the paper robot's DOF order. Nothing in spacectl
reads these to compute a result: they are only printed next to ours.
"""

from __future__ import annotations

__all__ = ["CASE_OF_SCENARIO", "CTC", "CTC_SMC", "LAWS", "TABLE4_RMS_ERROR", "TABLE5_RMS_INPUT", "TDE_SMC"]

CASE_OF_SCENARIO = {"case_a": "A", "case_b": "B", "case_c": "C"}
"""The shipped paper scenarios (file stems) of the paper's Cases A-C; Case D is ``case_d``."""

CTC, CTC_SMC, TDE_SMC = "ctc", "ctc_smc", "tde_smc"
"""The paper's three control laws as spacectl's controller types: CTC (Eq. 25), CTC-SMC (Eqs. 29-35) and
TDE-SMC (Eqs. 36-40). A shipped scenario's controller is the paper's law by its ``type``, whatever its name."""

LAWS = {CTC: "CTC", CTC_SMC: "CTC-SMC", TDE_SMC: "TDE-SMC"}
"""The paper's name of each law."""

TABLE4_RMS_ERROR: dict[tuple[str, str], tuple[float, ...]] = {
    ("A", "ctc"): (4.09e-4, 1.53e-4, 1.30e-3, 4.67e-2, 3.19e-2, 1.15e-2, 3.29e-2, 4.48e-2, 3.09e-2),
    ("B", "ctc"): (4.16e-4, 1.71e-4, 1.50e-3, 5.06e-2, 3.78e-2, 1.96e-2, 3.93e-2, 4.66e-2, 3.37e-2),
    ("C", "ctc"): (4.65e-4, 1.80e-4, 1.57e-3, 5.31e-2, 3.98e-2, 2.01e-2, 4.15e-2, 5.10e-2, 3.67e-2),
    ("A", "ctc_smc"): (3.03e-6, 4.30e-7, 4.95e-5, 6.92e-4, 1.43e-3, 1.54e-3, 3.36e-4, 1.22e-3, 1.66e-3),
    ("B", "ctc_smc"): (1.59e-4, 1.37e-4, 1.44e-2, 1.98e-2, 1.66e-2, 1.71e-2, 2.02e-2, 1.64e-2, 1.65e-2),
    ("C", "ctc_smc"): (5.82e-4, 9.17e-5, 1.68e-2, 2.00e-2, 3.38e-2, 1.75e-2, 2.55e-2, 2.52e-2, 1.94e-2),
    ("A", "tde_smc"): (8.42e-6, 2.13e-6, 1.50e-4, 6.60e-4, 1.42e-3, 1.55e-3, 3.68e-4, 1.18e-3, 1.67e-3),
    ("B", "tde_smc"): (5.29e-6, 1.93e-6, 1.13e-4, 6.61e-4, 1.42e-3, 1.55e-3, 3.69e-4, 1.18e-3, 1.67e-3),
    ("C", "tde_smc"): (5.92e-6, 2.02e-6, 1.20e-4, 6.64e-4, 1.43e-3, 1.55e-3, 3.80e-4, 1.18e-3, 1.68e-3),
}

TABLE5_RMS_INPUT: dict[tuple[str, str], tuple[float, ...]] = {
    ("A", "ctc"): (1.37, 0.411, 0.501, 0.318, 0.239, 0.0251, 0.173, 0.289, 0.0231),
}
