"""The paper's recorded metrics, one golden set: baselines/paper.json, the metrics of every paper run
(Cases A-D and the 1 ms CTC) with the tolerances of ``spacectl check``.

Regenerate it with ``make baseline`` (runs the paper's scenarios into runs/check, then ``spacectl baseline
--tolerances baselines/paper.tolerances.yaml -o baselines/paper.json``), and only when a change of the
numbers is meant: the commit that does so says why. ``make check`` holds the runs to the baseline's
tolerances (rtol 1e-6, for another machine's round-off); the physics tests hold what they recompute on this
machine to the bit-level criterion below, against the same numbers.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from spacectl.views.baseline import Baseline, read_baseline

GOLDEN = Path(__file__).resolve().parents[2] / "baselines" / "paper.json"
RTOL, ATOL = 1e-9, 1e-12  # issue 12's criterion for "the same numbers": round-off of a reordered sum


@cache
def _baseline() -> Baseline:
    return read_baseline(GOLDEN)


def recorded(run: str) -> dict[str, dict[str, float]]:
    """The recorded per-DOF indicators of a paper run ("case_c/ctc"): ``{"rms_error": {dof: value}, ...}``."""
    metrics = _baseline().runs[run].metrics
    assert metrics is not None, f"{run} diverged in the baseline"
    return metrics


def assert_matches_recorded(m, run: str) -> None:
    """Metrics ``m`` of a paper run ("case_c/ctc") equal those recorded in baselines/paper.json to 1e-9
    relative or 1e-12 absolute, DOF by DOF (Eq. 43's RMS of the error and of the input)."""
    golden = recorded(run)
    for key in ("rms_error", "rms_input"):
        got = getattr(m, key)
        assert got.keys() == golden[key].keys(), (run, key)
        for dof, value in golden[key].items():
            assert got[dof] == pytest.approx(value, rel=RTOL, abs=ATOL), (run, key, dof)
