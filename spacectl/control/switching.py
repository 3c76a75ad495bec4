"""The switching function of the sliding-mode terms: sgn(s) (Eq. 32) or the boundary layer sat(s, psi) (Eq. 35)."""

from __future__ import annotations

import numpy as np

from ..model.spatial import jit

__all__ = ["SAT", "SGN", "switch"]

SGN = 0
SAT = 1


@jit
def switch(s: np.ndarray, psi: np.ndarray, mode: int) -> np.ndarray:
    """sat(s_i, psi_i) = s_i / |s_i| if |s_i| > psi_i else s_i / psi_i (Eq. 35); sgn(s) when mode is SGN."""
    out = np.empty(s.shape[0])
    for i in range(s.shape[0]):
        if mode == SAT and abs(s[i]) <= psi[i]:
            out[i] = s[i] / psi[i]
        elif s[i] > 0.0:
            out[i] = 1.0
        elif s[i] < 0.0:
            out[i] = -1.0
        else:
            out[i] = 0.0
    return out
