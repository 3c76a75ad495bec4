"""The Markdown report of the paper's scenarios: our RMS indicators (Eq. 43) beside the paper's Tables 4-5,
the Case D sweep, the diverged runs, and a check of the paper's three claims (Section 4.5) on our numbers.

It reads the run store only (never re-simulates), so the report can be rebuilt from ``runs/`` alone.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

from .metrics import sci
from .paper import CASE_OF_SCENARIO, TABLE4_RMS_ERROR, TABLE5_RMS_INPUT
from .store import StoredRun, find_runs

__all__ = ["render_markdown"]

CONTROLLERS = ("ctc", "ctc_smc", "tde_smc")
LABEL = {"ctc": "CTC", "ctc_smc": "CTC-SMC", "tde_smc": "TDE-SMC"}


def _index(runs: Iterable[StoredRun]) -> dict[tuple[str, str], dict]:
    return {(r.scenario, r.controller): r.metrics for r in runs}


def _values(metrics: dict, key: str) -> list[float] | None:
    block = metrics.get(key)
    return None if block is None else list(block.values())


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _beside_paper(index: dict, key: str, paper: dict, title: str, unit: str) -> list[str]:
    dofs = None
    rows = []
    for scenario, case in CASE_OF_SCENARIO.items():
        for ctrl in CONTROLLERS:
            m = index.get((scenario, ctrl))
            if m is None:
                continue
            dofs = dofs or list((m.get(key) or m.get("rms_error") or {}).keys())
            ours = _values(m, key)
            blank = [""] * (len(dofs) - 1)
            ours_cells = [sci(v) for v in ours] if ours else [f"diverged at t={m.get('diverged_at')}", *blank]
            rows.append([case, LABEL[ctrl], "spacectl", *ours_cells])
            if (case, ctrl) in paper:
                rows.append([case, LABEL[ctrl], "paper", *(sci(v) for v in paper[(case, ctrl)])])
    if not rows:
        return []
    return [f"## {title}", "", f"Units: {unit}.", "", *_table(["case", "controller", "source", *dofs], rows), ""]


def _case_d(index: dict) -> list[str]:
    rows = [(c, m) for (s, c), m in sorted(index.items()) if s == "case_d"]
    if not rows:
        return []
    ok = [m["rms_error"] for _, m in rows if m.get("rms_error")]
    if not ok:
        return []  # every Case D run diverged: they are listed with the diverged runs
    dofs = list(ok[0])
    body = [[c, *(sci(v) for v in (_values(m, "rms_error") or [None] * len(dofs)))] for c, m in rows]
    return ["## Case D: TDE-SMC against the time delay (RMS error, m and rad)", "",
            *_table(["controller", *dofs], body), ""]  # fmt: skip


def _diverged(index: dict) -> list[str]:
    rows = [[s, c, str(m.get("diverged_at"))] for (s, c), m in sorted(index.items()) if m.get("status") != "ok"]
    if not rows:
        return []
    return ["## Runs that diverged", "", *_table(["scenario", "controller", "diverged at (s)"], rows), ""]


def _max_rms(index: dict, scenario: str, ctrl: str) -> float | None:
    m = index.get((scenario, ctrl))
    values = m and _values(m, "rms_error")
    return max(values) if values else None


def _claims(index: dict) -> list[str]:
    """The paper's claims of Section 4.5, each evaluated on our stored numbers."""
    out = ["## The paper's claims, on our numbers", ""]
    ctc_a, smc_a, tde_a = (_max_rms(index, "case_a", c) for c in CONTROLLERS)
    if None not in (ctc_a, smc_a, tde_a):
        holds = smc_a < ctc_a / 10 and tde_a < ctc_a / 10
        out.append(
            f"1. *Case A: both SMCs 1-2 orders of magnitude more accurate than CTC.* Largest RMS error: CTC "
            f"{ctc_a:.2e}, CTC-SMC {smc_a:.2e}, TDE-SMC {tde_a:.2e}: **{'holds' if holds else 'does not hold'}**."
            " With the exact model, CTC cancels the dynamics and tracks to numerical precision; the paper's CTC"
            " row cannot come from the stated gains (parameters.md)."
        )
    rows = {c: [_max_rms(index, s, c) for s in ("case_a", "case_b", "case_c")] for c in CONTROLLERS}
    if all(None not in v for v in rows.values()):
        growth = {c: v[2] / v[0] for c, v in rows.items()}
        immune = growth["tde_smc"] < 3.0 and growth["tde_smc"] < min(growth["ctc"], growth["ctc_smc"])
        out.append(
            "2. *Cases B, C degrade CTC and CTC-SMC; TDE-SMC almost immune.* Largest RMS error, A -> B -> C: "
            + "; ".join(f"{LABEL[c]} " + " -> ".join(f"{x:.2e}" for x in v) for c, v in rows.items())
            + f" (C/A: {', '.join(f'{LABEL[c]} {g:.3g}x' for c, g in growth.items())}):"
            f" **{'holds' if immune else 'does not hold'}** for the TDE-SMC's immunity."
        )
    sweep = {c: _max_rms(index, "case_d", c) for c in ("tde_smc_0p5ms", "tde_smc_1ms", "tde_smc_2ms", "tde_smc_4ms")}
    if None not in sweep.values():
        ratios = [sweep["tde_smc_1ms"] / sweep["tde_smc_0p5ms"], sweep["tde_smc_2ms"] / sweep["tde_smc_1ms"]]
        yaw_of = {c: (index[("case_d", c)].get("rms_error") or {}).get("base_yaw", math.nan) for c in sweep}
        yaw = yaw_of["tde_smc_2ms"] / yaw_of["tde_smc_1ms"]
        out.append(
            "3. *Case D: 0.5 and 1 ms equally accurate, 2 ms an order worse in base attitude, 4 ms still better than"
            " the other two controllers.* Largest RMS error at 0.5, 1, 2, 4 ms: "
            + ", ".join(f"{v:.2e}" for v in sweep.values())
            + f"; each doubling of delta multiplies it by {ratios[0]:.2f}, {ratios[1]:.2f}: the TDE error is"
            f" O(delta). 0.5 ms equal to 1 ms: **{'holds' if ratios[0] < 1.3 else 'does not hold'}**; 2 ms an order"
            f" worse in base attitude (base_yaw RMS x{yaw:.2f} from 1 ms):"
            f" **{'holds' if yaw > 5 else 'does not hold'}**."
        )
        smc_c, ctc_c = _max_rms(index, "case_c", "ctc_smc"), _max_rms(index, "case_c", "ctc")
        if smc_c is not None and ctc_c is not None:
            t4 = sweep["tde_smc_4ms"]
            verdict = "holds" if t4 < min(smc_c, ctc_c) else "does not hold"
            out.append(
                f"   At 4 ms ({t4:.2e}) it is {'better' if t4 < smc_c else 'worse'} than Case C's CTC-SMC ({smc_c:.2e})"
                f" and {'better' if t4 < ctc_c else 'worse'} than Case C's CTC ({ctc_c:.2e}): **{verdict}**."
            )
    return [*out, ""] if len(out) > 2 else []


def _periods(index: dict) -> str:
    """The sampling period of each controller in Cases A-C, read from the stored runs."""
    periods = {}
    for (scenario, ctrl), m in index.items():
        if scenario in CASE_OF_SCENARIO and ctrl in LABEL and m.get("period") is not None:
            periods.setdefault(LABEL[ctrl], set()).add(m["period"] * 1e3)
    return ", ".join(f"{c} {'/'.join(f'{p:g}' for p in sorted(v))} ms" for c, v in periods.items()) or "unknown"


def render_markdown(store: str | Path | list[StoredRun]) -> str:
    """The report of every paper run found under ``store`` (a path, or runs already found)."""
    index = _index(store if isinstance(store, list) else find_runs(store))
    parts = [
        "# spacectl: the paper's scenarios",
        "",
        "Zhang et al., adaptive robust decoupling control of multi-arm space robots using time-delay estimation."
        " Our numbers come from `spacectl run scenarios/paper/*.yaml`; the paper's from its Tables 4-5 as decoded"
        " in `../shared/paper/parameters.md`. Every choice the paper leaves open is commented in the scenario files."
        " We never tune to match the paper.",
        "",
        *_beside_paper(index, "rms_error", TABLE4_RMS_ERROR, "RMS tracking error beside Table 4", "m and rad"),
        *_beside_paper(
            index,
            "rms_input",
            TABLE5_RMS_INPUT,
            "RMS input beside Table 5",
            "N and N m; only the paper's CTC Case A row is legible",
        ),
        *_case_d(index),
        *_diverged(index),
        *_claims(index),
        "## Why our numbers differ from the paper's",
        "",
        "- CTC: with the exact model and the paper's force-level gains, Eq. 26 makes the error dynamics exact; the"
        " residual is integration round-off (Case A) or the response of very stiff gains to 0.2 N disturbances and"
        " to the payload (Cases B, C). KP e at the paper's CTC errors would need kN m, while its Table 5 reports"
        " 0.3 N m: its CTC rows cannot be reproduced from the stated law and gains.",
        "- Lambda, psi and Case A's G are not given by the paper; we use Lambda = 5, psi = 0.05 and Case B's G.",
        "- TDE-SMC: q''(t - delta) is estimated as (dq_k - dq_{k-1}) / delta, the mean acceleration over the held"
        " period; the paper does not say how it obtains it.",
        "- Sampling periods in these runs: " + _periods(index) + ". At the paper's 1 ms controller rate the"
        " zero-order-held CTC diverges (see above), so the claims compare a CTC sampled faster than the SMCs.",
        "",
    ]
    return "\n".join(p for p in parts if p is not None) + "\n"
