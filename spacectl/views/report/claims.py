"""The paper's claims of Section 4.5, each judged on the stored numbers of the runs that are the shipped
paper cases (by scenario hash). The controllers are the paper's laws by their type in the shipped scenario
(:data:`spacectl.views.paper.LAWS`), named as that scenario names them. A claim whose runs are missing or
diverged is not judged.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..paper import CASE_OF_SCENARIO, CTC, CTC_SMC, LAWS, TDE_SMC
from .collect import Collection

__all__ = ["Claim", "claims"]


@dataclass(frozen=True)
class Claim:
    """A claim of the paper, the numbers it is judged on, and one verdict per part of it."""

    number: int
    statement: str
    evidence: str
    verdicts: list[tuple[str, bool]]


def _of_law(c: Collection, stem: str, law: str) -> list[tuple[float, str]]:
    """(period, name) of the controllers of the paper's ``law`` in the shipped case ``stem``, by period: read
    from the case's resolved scenario, so the names are the shipped file's, not this module's."""
    group = c.paper_group(stem)
    controllers = (group.document.get("controllers") or {}) if group else {}
    found = [(float(s.get("period") or 0.0), name) for name, s in controllers.items() if s and s.get("type") == law]
    return sorted(found)


def _metrics(c: Collection, stem: str, controller: str) -> dict | None:
    group = c.paper_group(stem)
    run = next((r for r in group.runs if r.controller == controller), None) if group else None
    return run.metrics if run is not None else None


def _max_rms(c: Collection, stem: str, law: str) -> float | None:
    """The largest RMS error over the DOFs of the case's one controller of ``law`` (None: not one, or not run)."""
    named = _of_law(c, stem, law)
    if len(named) != 1:
        return None
    values = (_metrics(c, stem, named[0][1]) or {}).get("rms_error")
    return max(values.values()) if values else None


def _claim_1(c: Collection) -> Claim | None:
    ctc, smc, tde = (_max_rms(c, "case_a", law) for law in (CTC, CTC_SMC, TDE_SMC))
    if ctc is None or smc is None or tde is None:
        return None
    return Claim(
        1,
        "Case A: both SMCs are 1-2 orders of magnitude more accurate than CTC.",
        f"Largest RMS error: {LAWS[CTC]} {ctc:.2e}, {LAWS[CTC_SMC]} {smc:.2e}, {LAWS[TDE_SMC]} {tde:.2e}. With the"
        " exact model CTC cancels the dynamics and tracks to numerical precision; the paper's CTC row cannot come"
        " from the stated gains (docs/paper.md).",
        [("both SMCs at least 10x below CTC", smc < ctc / 10 and tde < ctc / 10)],
    )


def _claim_2(c: Collection) -> Claim | None:
    rows = {law: [_max_rms(c, stem, law) for stem in CASE_OF_SCENARIO] for law in LAWS}
    if any(None in v for v in rows.values()):
        return None
    growth = {law: v[-1] / v[0] for law, v in rows.items()}
    immune = growth[TDE_SMC] < 3.0 and growth[TDE_SMC] < min(growth[CTC], growth[CTC_SMC])
    path = "; ".join(f"{LAWS[law]} " + " -> ".join(f"{x:.2e}" for x in v) for law, v in rows.items())
    return Claim(
        2,
        "Cases B, C: the disturbances and the payload degrade CTC and CTC-SMC; TDE-SMC is almost immune.",
        f"Largest RMS error, A -> B -> C: {path} (C / A: "
        + ", ".join(f"{LAWS[law]} {g:.3g}x" for law, g in growth.items())
        + ").",
        [("TDE-SMC grows less than 3x from A to C, and less than the other two", immune)],
    )


def _ms(period: float) -> str:
    return f"{period * 1e3:g} ms"


def _claim_3(c: Collection) -> Claim | None:
    """Case D's TDE-SMCs, by their time delay (the control period): the paper's 0.5, 1, 2 and 4 ms."""
    sweep = _of_law(c, "case_d", TDE_SMC)
    rms = [((_metrics(c, "case_d", name) or {}).get("rms_error") or {}) for _, name in sweep]
    if len(sweep) != 4 or not all(rms):
        return None
    periods = [p for p, _ in sweep]
    v = [max(r.values()) for r in rms]
    ratios = [v[1] / v[0], v[2] / v[1]]
    verdicts = [(f"{_ms(periods[0])} as accurate as {_ms(periods[1])} (within 1.3x)", ratios[0] < 1.3)]
    evidence = (
        f"Largest RMS error at {', '.join(f'{p * 1e3:g}' for p in periods)} ms: "
        + ", ".join(f"{x:.2e}" for x in v)
        + f"; each doubling of delta multiplies it by {ratios[0]:.2f}, {ratios[1]:.2f}."
    )
    yaw_1, yaw_2 = rms[1].get("base_yaw"), rms[2].get("base_yaw")
    if yaw_1 and yaw_2 is not None:
        evidence += f" base_yaw RMS from {periods[1] * 1e3:g} to {_ms(periods[2])}: x{yaw_2 / yaw_1:.2f}."
        verdicts.append((f"{_ms(periods[2])} an order worse in base attitude (base_yaw x5 or more)", yaw_2 / yaw_1 > 5))
    smc_c, ctc_c = _max_rms(c, "case_c", CTC_SMC), _max_rms(c, "case_c", CTC)
    if smc_c is not None and ctc_c is not None:
        last = _ms(periods[3])
        evidence += f" At {last} {v[3]:.2e} against Case C's {LAWS[CTC_SMC]} {smc_c:.2e} and {LAWS[CTC]} {ctc_c:.2e}."
        verdicts.append((f"{last} still better than Case C's CTC-SMC and CTC", v[3] < min(smc_c, ctc_c)))
    return Claim(
        3,
        "Case D: 0.5 and 1 ms equally accurate, 2 ms an order worse in base attitude, 4 ms still better than the"
        " other two controllers.",
        evidence,
        verdicts,
    )


def claims(collection: Collection) -> list[Claim]:
    """The claims that the present paper runs allow to judge."""
    return [claim for claim in (_claim_1(collection), _claim_2(collection), _claim_3(collection)) if claim]
