"""The paper's claims of Section 4.5, each judged on the stored numbers of the runs that are the shipped
paper cases (by scenario hash). A claim whose runs are missing or diverged is not judged.
"""

from __future__ import annotations

from dataclasses import dataclass

from .collect import Collection

__all__ = ["Claim", "claims"]

LABEL = {"ctc": "CTC", "ctc_smc": "CTC-SMC", "tde_smc": "TDE-SMC"}
SWEEP = ("tde_smc_0p5ms", "tde_smc_1ms", "tde_smc_2ms", "tde_smc_4ms")


@dataclass(frozen=True)
class Claim:
    """A claim of the paper, the numbers it is judged on, and one verdict per part of it."""

    number: int
    statement: str
    evidence: str
    verdicts: list[tuple[str, bool]]


def _metrics(collection: Collection, stem: str, controller: str) -> dict | None:
    group = collection.paper_group(stem)
    run = next((r for r in group.runs if r.controller == controller), None) if group else None
    return run.metrics if run is not None else None


def _max_rms(collection: Collection, stem: str, controller: str) -> float | None:
    m = _metrics(collection, stem, controller)
    values = (m or {}).get("rms_error")
    return max(values.values()) if values else None


def _claim_1(c: Collection) -> Claim | None:
    ctc, smc, tde = (_max_rms(c, "case_a", k) for k in LABEL)
    if ctc is None or smc is None or tde is None:
        return None
    return Claim(
        1,
        "Case A: both SMCs are 1-2 orders of magnitude more accurate than CTC.",
        f"Largest RMS error: CTC {ctc:.2e}, CTC-SMC {smc:.2e}, TDE-SMC {tde:.2e}. With the exact model CTC cancels"
        " the dynamics and tracks to numerical precision; the paper's CTC row cannot come from the stated gains"
        " (docs/paper.md).",
        [("both SMCs at least 10x below CTC", smc < ctc / 10 and tde < ctc / 10)],
    )


def _claim_2(c: Collection) -> Claim | None:
    rows = {k: [_max_rms(c, s, k) for s in ("case_a", "case_b", "case_c")] for k in LABEL}
    if any(None in v for v in rows.values()):
        return None
    growth = {k: v[2] / v[0] for k, v in rows.items()}
    immune = growth["tde_smc"] < 3.0 and growth["tde_smc"] < min(growth["ctc"], growth["ctc_smc"])
    path = "; ".join(f"{LABEL[k]} " + " -> ".join(f"{x:.2e}" for x in v) for k, v in rows.items())
    return Claim(
        2,
        "Cases B, C: the disturbances and the payload degrade CTC and CTC-SMC; TDE-SMC is almost immune.",
        f"Largest RMS error, A -> B -> C: {path} (C / A: "
        + ", ".join(f"{LABEL[k]} {g:.3g}x" for k, g in growth.items())
        + ").",
        [("TDE-SMC grows less than 3x from A to C, and less than the other two", immune)],
    )


def _claim_3(c: Collection) -> Claim | None:
    sweep = {k: _max_rms(c, "case_d", k) for k in SWEEP}
    if None in sweep.values():
        return None
    v = [sweep[k] for k in SWEEP]
    ratios = [v[1] / v[0], v[2] / v[1]]
    yaw_of = {k: ((_metrics(c, "case_d", k) or {}).get("rms_error") or {}).get("base_yaw") for k in SWEEP}
    verdicts = [("0.5 ms as accurate as 1 ms (within 1.3x)", ratios[0] < 1.3)]
    evidence = (
        "Largest RMS error at 0.5, 1, 2, 4 ms: "
        + ", ".join(f"{x:.2e}" for x in v)
        + f"; each doubling of delta multiplies it by {ratios[0]:.2f}, {ratios[1]:.2f}."
    )
    if yaw_of["tde_smc_1ms"] and yaw_of["tde_smc_2ms"] is not None:
        yaw = yaw_of["tde_smc_2ms"] / yaw_of["tde_smc_1ms"]
        evidence += f" base_yaw RMS from 1 to 2 ms: x{yaw:.2f}."
        verdicts.append(("2 ms an order worse in base attitude (base_yaw x5 or more)", yaw > 5))
    smc_c, ctc_c = _max_rms(c, "case_c", "ctc_smc"), _max_rms(c, "case_c", "ctc")
    if smc_c is not None and ctc_c is not None:
        t4 = sweep["tde_smc_4ms"]
        evidence += f" At 4 ms {t4:.2e} against Case C's CTC-SMC {smc_c:.2e} and CTC {ctc_c:.2e}."
        verdicts.append(("4 ms still better than Case C's CTC-SMC and CTC", t4 < min(smc_c, ctc_c)))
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
