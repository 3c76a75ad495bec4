"""Regression check of stored runs against a baseline: every indicator per DOF and each run's status.

A baseline (JSON, :class:`Baseline`) holds, per run ``<scenario>/<controller>``, its status, divergence
time, sample count and the per-DOF indicators of ``metrics.json`` (Eq. 43's RMS error and input, peak and
final error, momentum drift), the provenance of the run (spacectl version, git commit, scenario and robot
hashes), and the tolerances with the reason (``why``) they are what they are.

A value passes when ``|now - baseline| <= atol + rtol * |baseline|`` (numpy.isclose's rule). rtol and
atol come from the most specific entry that sets them, from general to specific: the defaults,
``metrics.<metric>``, ``dofs.<dof>``, ``runs.<run>``, ``runs.<run>.metrics.<metric>``,
``runs.<run>.dofs.<dof>``. A status change (ok to diverged or back), a divergence time that moves by more
than ``time_atol``, a different sample count, a missing or an extra run, a missing or an extra DOF all fail.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal, get_args

from pydantic import Field

from ..schema.robot import Finite, Strict
from ..sim.result import Status
from ..store.runs import StoredRun

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_MOMENTUM_ATOL",
    "DEFAULT_RTOL",
    "DEFAULT_TIME_ATOL",
    "DEFAULT_WHY",
    "FORMAT",
    "METRICS",
    "Baseline",
    "CheckResult",
    "Drift",
    "RunCheck",
    "Tolerances",
    "TolerancesFile",
    "check",
    "drift_cells",
    "make_baseline",
    "render_json",
    "render_junit",
    "render_markdown",
]

FORMAT = 1
MetricName = Literal["rms_error", "rms_input", "peak_error", "final_error", "momentum_drift"]
METRICS: tuple[str, ...] = get_args(MetricName)
"""The per-DOF indicators of ``metrics.json`` a baseline holds (momentum_drift: ``linear``, ``angular``)."""

DEFAULT_RTOL = 1e-6
DEFAULT_ATOL = 1e-12
DEFAULT_MOMENTUM_ATOL = 1e-10
DEFAULT_TIME_ATOL = 0.01
DEFAULT_WHY = (
    "spacectl's measured defaults: rtol 1e-6, atol 1e-12 (momentum_drift: atol 1e-10), time_atol 0.01 s. "
    "The paper runs were bit-identical over reruns, -j 1 and -j 2, a fresh clone with a fresh venv and numba "
    "cache, and generic-CPU machine code. Round-off-level perturbations (a 1-ulp initial state, 1-ulp masses "
    "and inertias) moved well-resolved values by at most 1.8e-9 relative (rms_input 2e-13) and values at "
    "round-off level (the exact-model CTC's errors, 5e-12 to 6e-10) by at most 7e-17 absolute; the momentum drift, "
    "itself round-off (1e-14 to 6e-13), by up to 1.2e-13. rtol 1e-6 leaves a factor 500 over the worst "
    "relative change and is 1000 times finer than the paper's three significant digits; atol 1e-12 sits "
    "10^4 above that noise and 5 below the smallest CTC error (4.8e-12); no divergence time moved."
)

NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
RunLabel = Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*/[A-Za-z0-9][A-Za-z0-9_.-]*$")]


# == the baseline document ================================================================================


class Tolerance(Strict):
    """rtol and/or atol for some values; an unset one keeps the more general setting."""

    rtol: NonNegative | None = None
    atol: NonNegative | None = None


class RunTolerance(Tolerance):
    """One run's tolerances: its own rtol/atol, then per metric and per DOF within it."""

    metrics: dict[MetricName, Tolerance] = Field(default_factory=dict)
    dofs: dict[str, Tolerance] = Field(default_factory=dict)


class Tolerances(Strict):
    """Default rtol/atol, the divergence-time tolerance (s), and the overrides per metric, DOF and run."""

    rtol: NonNegative = DEFAULT_RTOL
    atol: NonNegative = DEFAULT_ATOL
    time_atol: NonNegative = Field(default=DEFAULT_TIME_ATOL, description="diverged_at tolerance (s)")
    metrics: dict[MetricName, Tolerance] = Field(
        default_factory=lambda: {"momentum_drift": Tolerance(atol=DEFAULT_MOMENTUM_ATOL)},
        description="per-metric overrides (default: the momentum drift, round-off itself, at atol 1e-10)",
    )
    dofs: dict[str, Tolerance] = Field(default_factory=dict)
    runs: dict[RunLabel, RunTolerance] = Field(default_factory=dict)

    def with_defaults(self, rtol: float | None = None, atol: float | None = None) -> Tolerances:
        """These tolerances with other defaults (None keeps one); the overrides stay."""
        updates = {k: v for k, v in (("rtol", rtol), ("atol", atol)) if v is not None}
        return self.model_copy(update=updates)

    def value(self, run: str, metric: str, dof: str) -> tuple[float, float]:
        """(rtol, atol) of one value: the most specific setting of each."""
        layers: list[Tolerance | None] = [self.metrics.get(metric), self.dofs.get(dof)]  # type: ignore[call-overload]
        own = self.runs.get(run)
        if own is not None:
            layers += [own, own.metrics.get(metric), own.dofs.get(dof)]  # type: ignore[call-overload]
        rtol, atol = self.rtol, self.atol
        for layer in layers:
            if layer is not None:
                rtol = rtol if layer.rtol is None else layer.rtol
                atol = atol if layer.atol is None else layer.atol
        return rtol, atol


class TolerancesFile(Tolerances):
    """A file of tolerances for ``spacectl baseline --tolerances``: :class:`Tolerances` and their ``why``."""

    why: str = Field(min_length=1)


class RunProvenance(Strict):
    """What made a baseline run (from its ``provenance.json``)."""

    spacectl_version: str | None = None
    git_commit: str | None = None
    git_dirty: bool | None = None
    scenario_sha256: str | None = None
    robot_sha256: str | None = None


class BaselineRun(Strict):
    """One run of a baseline: status, divergence time, samples, the indicators (null when diverged)."""

    status: Literal["ok", "diverged"]
    diverged_at: Finite | None = None
    samples: Annotated[int, Field(ge=0)]
    metrics: dict[MetricName, dict[str, Finite]] | None
    provenance: RunProvenance = Field(default_factory=RunProvenance)


class Baseline(Strict):
    """A baseline file (``spacectl baseline``), read back by ``spacectl check``."""

    format: Literal[1]
    why: str
    tolerances: Tolerances = Field(default_factory=Tolerances)
    runs: dict[RunLabel, BaselineRun] = Field(min_length=1)

    def semantic_problems(self) -> list[tuple[tuple[Hashable, ...], str]]:
        """Per-run tolerances name runs of the baseline; ok runs have metrics, diverged ones a time."""
        problems: list[tuple[tuple[Hashable, ...], str]] = []
        for label in self.tolerances.runs:
            if label not in self.runs:
                problems.append((("tolerances", "runs", label), f"no run {label!r} in the baseline"))
        for label, run in self.runs.items():
            if run.status == Status.OK and run.metrics is None:
                problems.append((("runs", label, "metrics"), "an ok run needs its metrics"))
            if run.status == Status.OK and run.diverged_at is not None:
                problems.append((("runs", label, "diverged_at"), "an ok run has no divergence time (null)"))
            if run.status == Status.DIVERGED and run.diverged_at is None:
                problems.append((("runs", label, "diverged_at"), "a diverged run needs its divergence time"))
            if run.status == Status.DIVERGED and run.metrics is not None:
                problems.append((("runs", label, "metrics"), "a diverged run has no metrics (null)"))
        return problems


def _label(run: StoredRun) -> str:
    return f"{run.scenario}/{run.controller}"


def _baseline_run(run: StoredRun) -> dict[str, Any]:
    m, prov = run.metrics, run.provenance
    ok = m["status"] == Status.OK
    return {
        "status": m["status"],
        "diverged_at": m["diverged_at"],
        "samples": m["samples"],
        "metrics": {name: m[name] for name in METRICS} if ok else None,
        "provenance": {key: prov.get(key) for key in RunProvenance.model_fields},
    }


def make_baseline(runs: Sequence[StoredRun], tolerances: Tolerances, why: str) -> dict[str, Any]:
    """The baseline document of ``runs`` (JSON-ready), sorted by run; raises ValueError on a repeated run."""
    by_label: dict[str, StoredRun] = {}
    for run in runs:
        if _label(run) in by_label:
            raise ValueError(f"run {_label(run)} given twice ({by_label[_label(run)].path} and {run.path})")
        by_label[_label(run)] = run
    unknown = sorted(set(tolerances.runs) - set(by_label))
    if unknown:
        raise ValueError(f"tolerances for runs not given: {', '.join(unknown)}")
    document = {
        "format": FORMAT,
        "why": why,
        "tolerances": tolerances.model_dump(exclude_none=True, exclude={"why"}),  # a TolerancesFile keeps it apart
        "runs": {label: _baseline_run(by_label[label]) for label in sorted(by_label)},
    }
    Baseline.model_validate(document)  # what is written reads back
    return document


# == comparison ===========================================================================================


@dataclass(frozen=True)
class Drift:
    """One cell that moved: run, what (a metric, ``status``, ``diverged_at``, ``samples`` or ``run``), DOF."""

    run: str
    metric: str
    dof: str
    baseline: float | str | None
    now: float | str | None
    tolerance: str

    @property
    def relative_change(self) -> float | None:
        """(now - baseline) / |baseline|, where both are numbers and the baseline is not zero."""
        b, n = self.baseline, self.now
        if not _number(b) or not _number(n) or b == 0.0:
            return None
        return (n - b) / abs(b)  # type: ignore[operator]


@dataclass(frozen=True)
class RunCheck:
    """One run's check: what drifted, how many values were compared, its scenario hash then and now."""

    run: str
    drifts: tuple[Drift, ...]
    compared: int
    baseline_sha256: str | None = None
    now_sha256: str | None = None
    baseline_commit: str | None = None
    now_commit: str | None = None

    @property
    def passed(self) -> bool:
        return not self.drifts

    @property
    def scenario_changed(self) -> bool:
        return None not in (self.baseline_sha256, self.now_sha256) and self.baseline_sha256 != self.now_sha256

    def cause(self) -> str | None:
        """The likely cause of a failing run's drift, as a sentence; None for a passing run."""
        if self.passed or self.drifts[0].metric == "run":
            return None
        if self.scenario_changed:
            return (
                f"{self.run}: its scenario changed since the baseline (sha256 {_short(self.baseline_sha256)} -> "
                f"{_short(self.now_sha256)}): the likely cause; regenerate the baseline if the change is meant"
            )
        return (
            f"{self.run}: same scenario as the baseline: the code or the environment moved the numbers "
            f"(baseline commit {self.baseline_commit or 'unknown'}, now {self.now_commit or 'unknown'})"
        )


@dataclass(frozen=True)
class CheckResult:
    """The check of a set of runs against a baseline (runs in baseline order, then the extra ones)."""

    baseline: str
    tolerances: Tolerances
    runs: tuple[RunCheck, ...]
    drifts: tuple[Drift, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "drifts", tuple(d for r in self.runs for d in r.drifts))

    @property
    def passed(self) -> bool:
        return not self.drifts

    def summary(self) -> str:
        """One line: what was compared and whether it passed."""
        t = self.tolerances
        compared = sum(r.compared for r in self.runs)
        if self.passed:
            return (
                f"ok: {len(self.runs)} runs, {compared} values within tolerance of {self.baseline} "
                f"(default rtol {t.rtol:g}, atol {t.atol:g})"
            )
        failed = sum(not r.passed for r in self.runs)
        kinds = Counter(d.metric if d.metric in ("run", "status") else "value" for d in self.drifts)
        parts = [f"{failed} of {_count(len(self.runs), 'run', 'runs')} differ from {self.baseline}"]
        words = {
            "value": ("value out of tolerance", "values out of tolerance"),
            "status": ("status change", "status changes"),
            "run": ("missing or extra run", "missing or extra runs"),
        }
        parts += [_count(kinds[k], *forms) for k, forms in words.items() if kinds[k]]
        return "FAIL: " + ", ".join(parts)


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def _status_text(status: str, diverged_at: float | None) -> str:
    return f"{status} at t={diverged_at:g} s" if diverged_at is not None else status


def _number(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _short(sha: str | None) -> str:
    return "unknown" if sha is None else sha[:12]


def _tolerance_text(rtol: float, atol: float) -> str:
    return f"rtol {rtol:g}, atol {atol:g}"


def _within(baseline: float, now: float, rtol: float, atol: float) -> bool:
    return math.isfinite(now) and abs(now - baseline) <= atol + rtol * abs(baseline)


def _compare_values(label: str, base: BaselineRun, now: Mapping[str, Any], t: Tolerances) -> tuple[list[Drift], int]:
    drifts: list[Drift] = []
    compared = 0
    for metric in METRICS:
        then_values = (base.metrics or {}).get(metric, {})  # type: ignore[call-overload]
        now_values = now.get(metric) or {}
        for dof in [*then_values, *(d for d in now_values if d not in then_values)]:
            rtol, atol = t.value(label, metric, dof)
            b, n = then_values.get(dof), now_values.get(dof)
            compared += 1
            if b is None or n is None or not _within(b, float(n), rtol, atol):
                drifts.append(Drift(label, metric, dof, b, n, _tolerance_text(rtol, atol)))
    return drifts, compared


def _check_run(label: str, base: BaselineRun, now: StoredRun, t: Tolerances) -> RunCheck:
    m = now.metrics
    drifts: list[Drift] = []
    compared = 1
    if m["status"] != base.status:
        then, now_status = _status_text(base.status, base.diverged_at), _status_text(m["status"], m["diverged_at"])
        drifts.append(Drift(label, "status", "", then, now_status, "equal"))
    elif base.status == Status.OK:
        value_drifts, n = _compare_values(label, base, m, t)
        drifts += value_drifts
        compared += n
    else:
        compared += 1
        b, n_at = base.diverged_at, m["diverged_at"]
        if b is None or n_at is None or abs(n_at - b) > t.time_atol:
            drifts.append(Drift(label, "diverged_at", "", b, n_at, f"atol {t.time_atol:g} s"))
    if m["status"] == base.status and m["samples"] != base.samples:
        drifts.append(Drift(label, "samples", "", base.samples, m["samples"], "equal"))
    return RunCheck(
        label,
        tuple(drifts),
        compared,
        baseline_sha256=base.provenance.scenario_sha256,
        now_sha256=now.provenance.get("scenario_sha256"),
        baseline_commit=_commit_text(base.provenance.git_commit, base.provenance.git_dirty),
        now_commit=_commit_text(now.provenance.get("git_commit"), now.provenance.get("git_dirty")),
    )


def _commit_text(commit: str | None, dirty: bool | None) -> str | None:
    return None if commit is None else commit[:12] + (" with uncommitted changes" if dirty else "")


def check(
    baseline: Baseline,
    runs: Iterable[StoredRun],
    *,
    name: str = "baseline",
    rtol: float | None = None,
    atol: float | None = None,
) -> CheckResult:
    """Check ``runs`` against ``baseline`` (``name``: how to call it in messages); ``rtol``/``atol`` replace
    the baseline's defaults (the per-metric, per-DOF and per-run settings still apply).

    Raises ValueError if two runs have the same scenario and controller.
    """
    t = baseline.tolerances.with_defaults(rtol, atol)
    now: dict[str, StoredRun] = {}
    for run in runs:
        if _label(run) in now:
            raise ValueError(f"run {_label(run)} given twice ({now[_label(run)].path} and {run.path})")
        now[_label(run)] = run
    checks = []
    for label, base in baseline.runs.items():
        if label in now:
            checks.append(_check_run(label, base, now[label], t))
        else:
            missing = Drift(label, "run", "", "present", "missing", "every baseline run")
            checks.append(RunCheck(label, (missing,), 0, baseline_sha256=base.provenance.scenario_sha256))
    for label in sorted(set(now) - set(baseline.runs)):
        extra = Drift(label, "run", "", "absent", "extra", "no run beyond the baseline")
        checks.append(RunCheck(label, (extra,), 0, now_sha256=now[label].provenance.get("scenario_sha256")))
    return CheckResult(name, t, tuple(checks))


# == renderers ============================================================================================

DRIFT_COLUMNS = ("run", "metric", "DOF", "baseline", "now", "relative change", "tolerance")


def _cell(value: float | str | None) -> str:
    if value is None:
        return "—"
    if _number(value):
        return f"{value:.6e}" if isinstance(value, float) else str(value)
    return str(value)


def drift_cells(drift: Drift) -> list[str]:
    """A drift as the cells of :data:`DRIFT_COLUMNS`."""
    rel = drift.relative_change
    rel_text = "" if rel is None else f"{rel:+.2e}"
    return [drift.run, drift.metric, drift.dof, _cell(drift.baseline), _cell(drift.now), rel_text, drift.tolerance]


def render_markdown(result: CheckResult) -> str:
    """A summary for a CI job to post: the one-line verdict, then the drift table and the likely causes."""
    lines = [f"### spacectl check: {'passed' if result.passed else 'FAILED'}", "", result.summary(), ""]
    if not result.passed:
        lines += ["| " + " | ".join(DRIFT_COLUMNS) + " |", "|" + "---|" * 3 + "---:|" * 3 + "---|"]
        lines += ["| " + " | ".join(drift_cells(d)) + " |" for d in result.drifts]
        causes = [c for r in result.runs if (c := r.cause()) is not None]
        if causes:
            lines += ["", *(f"- {c}" for c in causes)]
        lines.append("")
    return "\n".join(lines)


def _failure_message(run: RunCheck) -> str:
    first = run.drifts[0]
    if first.metric == "run":
        return f"{run.run}: {first.now} run ({'not in the baseline' if first.now == 'extra' else 'not given'})"
    what = "; ".join(
        f"{d.metric}{'.' + d.dof if d.dof else ''}: {_cell(d.baseline)} -> {_cell(d.now)}" for d in run.drifts[:3]
    )
    more = f" (and {len(run.drifts) - 3} more)" if len(run.drifts) > 3 else ""
    return f"{_count(len(run.drifts), 'difference', 'differences')} from the baseline: {what}{more}"


def render_junit(result: CheckResult) -> str:
    """JUnit XML: one test case per run (classname: its scenario), failing ones with the drifts as text."""
    suite = ET.Element(
        "testsuite",
        name="spacectl check",
        tests=str(len(result.runs)),
        failures=str(sum(not r.passed for r in result.runs)),
        errors="0",
        skipped="0",
    )
    ET.SubElement(ET.SubElement(suite, "properties"), "property", name="baseline", value=result.baseline)
    for run in result.runs:
        case = ET.SubElement(suite, "testcase", classname=run.run.split("/")[0], name=run.run)
        if not run.passed:
            failure = ET.SubElement(case, "failure", message=_failure_message(run), type="drift")
            rows = ["\t".join(DRIFT_COLUMNS), *("\t".join(drift_cells(d)) for d in run.drifts)]
            cause = run.cause()
            failure.text = "\n".join([*rows, *([cause] if cause else [])])
    root = ET.Element("testsuites", name="spacectl check", tests=suite.get("tests", "0"))
    root.set("failures", suite.get("failures", "0"))
    root.append(suite)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def render_json(result: CheckResult) -> str:
    """The check as JSON: verdict, summary, effective tolerances, and per run its drifts and cause."""
    doc = {
        "baseline": result.baseline,
        "passed": result.passed,
        "summary": result.summary(),
        "tolerances": result.tolerances.model_dump(exclude_none=True),
        "runs": [
            {
                "run": r.run,
                "passed": r.passed,
                "compared": r.compared,
                "scenario_changed": r.scenario_changed,
                "cause": r.cause(),
                "drifts": [
                    {
                        "metric": d.metric,
                        "dof": d.dof or None,
                        "baseline": d.baseline,
                        "now": d.now,
                        "relative_change": d.relative_change,
                        "tolerance": d.tolerance,
                    }
                    for d in r.drifts
                ],
            }
            for r in result.runs
        ],
    }
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"
