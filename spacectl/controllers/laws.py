"""The compiled dispatch over the built-in control laws, so one cached simulation loop serves them all."""

from __future__ import annotations

from ..spatial import jit
from .ctc import ctc_law
from .ctc_smc import ctc_smc_law
from .tde_smc import tde_smc_law

__all__ = ["builtin_law"]


@jit
def builtin_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data):
    """Run built-in law ``law_id`` (0 CTC, 1 CTC-SMC, 2 TDE-SMC)."""
    if law_id == 0:
        return ctc_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data)
    if law_id == 1:
        return ctc_smc_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data)
    return tde_smc_law(law_id, params, memory, t, q, dq, q_d, dq_d, ddq_d, model, data)
