"""The paper section of a report: present only when runs of the shipped paper scenarios are (by hash).

It holds ours beside Table 4 and the legible row of Table 5 with the ratio ours / paper, the Case D sweep
as RMS against delta (Fig. 13), the claims of Section 4.5 judged on our numbers, the reference-latency
diagnostic (a fitted hypothesis for the gap in the SMC rows, from the shipped diagnostic scenarios, never
the paper's own set-up) and the departures from the paper, which ``docs/paper.md`` documents: the section
carries that text as the package does (:func:`spacectl.files.shipped.paper_text`), so a report made by an
installed spacectl holds it as one made in a checkout.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ...files.shipped import paper_text
from ...sim.result import Status
from ..compare import diverged_text
from ..paper import CASE_OF_SCENARIO, TABLE4_RMS_ERROR
from .claims import Claim, claims
from .collect import Collection, ScenarioGroup
from .figures import Figure, delta_figure
from .tables import Cell, Row, Table, beside_paper, ratio_text

__all__ = ["LATENCY_PREFIX", "Latency", "PaperSection", "paper_section"]

LATENCY_PREFIX = "latency_case_"
DOC = "docs/paper.md"


@dataclass(frozen=True)
class Latency:
    """The reference-latency diagnostic: what was found, and ours / paper per arm joint of each run."""

    status: str
    table: Table | None = None
    taus: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class PaperSection:
    cases: list[str]  # "case_a: Case A (scenarios/paper/case_a.yaml)", ...
    tables: list[Table]
    case_d: Figure | None
    claims: list[Claim]
    latency: Latency
    departures: list[str]
    diverged: list[str]
    doc: str = ""  # docs/paper.md as the package carries it (Markdown), or why it is not there

    @property
    def doc_md(self) -> str:
        """:attr:`doc` for a Markdown report: its headings moved below the section's (level 4 on), outside code."""
        lines, code = [], False
        for line in self.doc.splitlines():
            code ^= line.startswith("```")
            lines.append("###" + line if line.startswith("#") and not code else line)
        return "\n".join(lines)


def _periods(collection: Collection) -> str:
    periods: dict[str, set[float]] = {}
    for stem in CASE_OF_SCENARIO:
        group = collection.paper_group(stem)
        for run in group.runs if group else []:
            if run.metrics.get("period") is not None:
                periods.setdefault(run.controller, set()).add(run.metrics["period"] * 1e3)
    text = ", ".join(f"{c} {'/'.join(f'{p:g}' for p in sorted(v))} ms" for c, v in sorted(periods.items()))
    return text or "unknown"


def _departures(collection: Collection) -> list[str]:
    return [
        "CTC: with the exact model and the paper's force-level gains, Eq. 26 makes the error dynamics exact; our"
        " residual is integration round-off (Case A) or the response of very stiff gains to the 0.2 N disturbances"
        " and to the payload (Cases B, C). KP e at the paper's CTC errors would need kN m, while its Table 5 reports"
        " 0.3 N m: its CTC rows cannot be reproduced from the stated law and gains.",
        "Lambda, psi and Case A's G are not given by the paper; the shipped cases use Lambda = 5, psi = 0.05 and"
        " Case B's G. Hbar and the TDE-SMC's G are listed with the wrong number of entries (docs/paper.md, gaps"
        " and choices).",
        "TDE-SMC: q''(t - delta) is estimated as (dq_k - dq_{k-1}) / delta, the mean acceleration over the held"
        " period; the paper does not say how it obtains it.",
        f"Sampling periods of the Case A-C runs: {_periods(collection)}. At the paper's 1 ms the zero-order-held"
        " CTC diverges (case_a_ctc_1ms), so the claims compare a CTC sampled faster than the SMCs.",
    ]


def _case_d(collection: Collection) -> Figure | None:
    group = collection.paper_group("case_d")
    if group is None:
        return None
    points = {
        r.controller: (r.metrics["period"], r.metrics["rms_error"])
        for r in group.ok_runs
        if r.metrics.get("period") and r.metrics.get("rms_error")
    }
    return delta_figure(points, "paper_case_d_delta")


def _latency(collection: Collection) -> Latency:
    shipped = sorted(s for s in collection.diagnostics.digests if s.startswith(LATENCY_PREFIX))
    if not shipped:
        where = collection.diagnostics.missing or "no latency_case_*.yaml in it"
        return Latency(
            f"The reference-latency diagnostic was not run: its scenarios (scenarios/diagnostics/"
            f"{LATENCY_PREFIX}*.yaml) are not among the shipped files ({where})."
        )
    groups = [g for g in collection.diagnostic_groups() if (g.diagnostic or "").startswith(LATENCY_PREFIX)]
    if not groups:
        return Latency(
            "The reference-latency diagnostic was not run: no run in these stores has the scenario hash of "
            + ", ".join(f"scenarios/diagnostics/{s}.yaml" for s in shipped)
            + "."
        )
    rows, dofs, taus, fits, misfits = [], None, [], [], []
    for group in sorted(groups, key=lambda g: g.diagnostic or ""):
        case = (group.diagnostic or "")[len(LATENCY_PREFIX) :].upper()
        tau = (group.document.get("trajectory") or {}).get("reference_latency")
        taus.append(f"{group.name}: tau = {tau * 1e3:.4g} ms" if isinstance(tau, int | float) else f"{group.name}")
        arms = [d for d in group.dofs if not d.startswith("base_")]
        dofs = dofs or arms
        for run in group.runs:
            paper = TABLE4_RMS_ERROR.get((case, run.controller))
            if paper is None:
                continue
            label = [group.name, f"Case {case}", run.controller]
            ours = run.metrics.get("rms_error")
            if ours is None:
                rows.append(Row(label, note=diverged_text(run.metrics.get("diverged_at"))))
                continue
            paper_of = dict(zip(group.dofs, paper, strict=False))
            ratios = [ours[d] / paper_of[d] for d in dofs]
            rows.append(Row(label, [Cell(ratio_text(r)) for r in ratios], kind="ratio"))
            fitting = all(LATENCY_FIT[0] <= r <= LATENCY_FIT[1] for r in ratios)
            (fits if fitting else misfits).append(f"{run.controller.upper().replace('_', '-')} Case {case}")
    table = Table(
        title="Reference latency: RMS error of the diagnostic runs / the paper's Table 4, arm joints",
        caption="A ratio near 1 means the latency reproduces the paper's number for that joint.",
        label_headers=["scenario", "case", "controller"],
        headers=[f"{d} [1]" for d in dofs or []],
        rows=rows,
        anchor="paper-latency",
        turned_label="DOF [1]",
    )
    band = f"{LATENCY_FIT[0]:g}-{LATENCY_FIT[1]:g}x"
    verdict = f" Within {band} of the paper on every arm joint: {', '.join(fits) or 'none'}."
    if misfits:
        verdict += f" Not explained (a ratio outside {band}): {', '.join(misfits)}."
    return Latency(
        "Hypothesis that fits, not the paper's stated set-up: the controllers receive the reference late,"
        " q_d(t - tau), while the error is measured against q_d(t) (a planner-to-controller delay). The diagnostic"
        " scenarios extend the paper cases with this latency only; the paper's CTC rows are not explained by it."
        + (verdict if rows else ""),
        table if rows else None,
        taus,
    )


LATENCY_FIT = (0.8, 1.25)
"""Ratios ours / paper counted as reproduced by the latency hypothesis."""


def _case_line(collection: Collection, group: ScenarioGroup) -> str:
    where = f"paper:{group.paper_case}, scenarios/paper/{group.paper_case}.yaml"
    return f"{group.name}: the shipped {where} (hash {group.digest[:12]})"


def _doc() -> str:
    """The text of docs/paper.md the package carries (or why there is none)."""
    try:
        return paper_text().strip()
    except OSError as exc:
        return f"{DOC} is not carried by this installation of spacectl ({exc.strerror or exc})."


def paper_section(collection: Collection) -> PaperSection | None:
    """The section, or None when no run is a shipped paper case."""
    groups = [g for g in collection.groups if g.paper_case is not None]
    if not groups:
        return None
    tables = [t for t in (beside_paper(collection, "rms_error"), beside_paper(collection, "rms_input")) if t]
    diverged = [
        f"{g.name}/{r.controller}: {diverged_text(r.metrics.get('diverged_at'))}"
        for g in groups
        for r in g.runs
        if r.metrics.get("status") != Status.OK
    ]
    return PaperSection(
        cases=[_case_line(collection, g) for g in groups],
        tables=tables,
        case_d=_case_d(collection),
        claims=claims(collection),
        latency=_latency(collection),
        departures=_departures(collection),
        diverged=diverged,
        doc=_doc(),
    )
