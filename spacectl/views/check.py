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
import re
import textwrap
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..files.errors import SpacectlFileError, one_line
from ..sim.result import Status
from ..store.runs import StoredRun
from .baseline import (
    DEFAULT_ATOL,
    DEFAULT_MOMENTUM_ATOL,
    DEFAULT_RTOL,
    DEFAULT_TIME_ATOL,
    DEFAULT_WHY,
    FORMAT,
    METRICS,
    Baseline,
    BaselineRun,
    FieldPath,
    Tolerances,
    TolerancesFile,
    baseline_from_document,
    flatten,
    make_baseline,
    read_baseline,
    run_label,
    same_value,
)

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
    "FieldChange",
    "RunCheck",
    "Tolerances",
    "TolerancesFile",
    "baseline_from_document",
    "check",
    "drift_cells",
    "make_baseline",
    "read_baseline",
    "render_json",
    "render_junit",
    "render_markdown",
    "render_text",
]

# == comparison ===========================================================================================


@dataclass(frozen=True)
class Drift:
    """One cell that moved: run, what (a metric, ``status``, ``diverged_at``, ``samples`` or ``run``), DOF;
    ``excess``: |now - baseline| over the tolerance of the value (None where it is not a number)."""

    run: str
    metric: str
    dof: str
    baseline: float | str | None
    now: float | str | None
    tolerance: str
    excess: float | None = None

    @property
    def relative_change(self) -> float | None:
        """(now - baseline) / |baseline|, where both are numbers and the baseline is not zero."""
        b, n = self.baseline, self.now
        if not _number(b) or not _number(n) or b == 0.0:
            return None
        return (n - b) / abs(b)  # type: ignore[operator]

    @property
    def is_value(self) -> bool:
        """Whether this is a per-DOF value (a metric), not a status, time, sample count or run."""
        return self.metric in METRICS


@dataclass(frozen=True)
class FieldChange:
    """One field of a run's resolved scenario that differs from the baseline's (``None``: absent)."""

    path: FieldPath
    baseline: Any
    now: Any
    absent_then: bool = False
    absent_now: bool = False
    fields: int = 1  # a section added or removed whole: its fields, said as one change

    def _side(self, absent: bool, value: Any) -> str:
        if absent:
            return "(absent)"
        return f"({self.fields} fields)" if self.fields > 1 else _value_text(value)

    def __str__(self) -> str:
        then, now = self._side(self.absent_then, self.baseline), self._side(self.absent_now, self.now)
        return f"{field_path_text(self.path)} {then} -> {now}"


def field_path_text(path: FieldPath) -> str:
    """A field path as ``--set`` takes it: keys and list indices joined by dots."""
    return one_line(".".join(str(part) for part in path)) or "<root>"


def _value_text(value: Any, limit: int = 40) -> str:
    text = one_line(json.dumps(value, ensure_ascii=False, allow_nan=True))
    return text if len(text) <= limit else text[: limit - 1] + "…"


def field_changes(then: Mapping[FieldPath, Any], now: Mapping[FieldPath, Any]) -> tuple[FieldChange, ...]:
    """The fields that differ between two flattened documents: the values changed first (in the baseline's
    order), then the sections and fields removed, then those added; a section removed or added whole is one
    change (``controllers.ctc (9 fields) -> (absent)``)."""
    changed = [
        FieldChange(path, value, now[path])
        for path, value in then.items()
        if path in now and not same_value(value, now[path])
    ]
    removed = [_gone(top, paths, then, absent_now=True) for top, paths in _whole(then, now).items()]
    added = [_gone(top, paths, now, absent_then=True) for top, paths in _whole(now, then).items()]
    return (*changed, *removed, *added)


def _whole(have: Mapping[FieldPath, Any], other: Mapping[FieldPath, Any]) -> dict[FieldPath, list[FieldPath]]:
    """The paths of ``have`` that ``other`` lacks, grouped under the shortest prefix that ``other`` has
    nothing under (in ``have``'s order)."""
    present = {path[:k] for path in other for k in range(1, len(path) + 1)}
    out: dict[FieldPath, list[FieldPath]] = {}
    for path in have:
        if path not in other:
            top = next(path[:k] for k in range(1, len(path) + 1) if path[:k] not in present)
            out.setdefault(top, []).append(path)
    return out


def _gone(top: FieldPath, paths: list[FieldPath], have: Mapping[FieldPath, Any], **absent: bool) -> FieldChange:
    """One change for the fields under ``top`` that one side lacks (``have``: the side that has them): the
    field itself when it is one, else the section with its count."""
    if len(paths) == 1:
        value = have[paths[0]]
        return FieldChange(paths[0], value, value, **absent)
    return FieldChange(top, None, None, fields=len(paths), **absent)


SHOWN_FIELDS = 3  # changed fields named in a cause line, then "and N more fields"


@dataclass(frozen=True)
class RunCheck:
    """One run's check: what drifted, how many values were compared, its scenario hash then and now, and
    the fields of its scenario that changed (None: not known, the baseline holds no copy of its scenario)."""

    run: str
    drifts: tuple[Drift, ...]
    compared: int
    baseline_sha256: str | None = None
    now_sha256: str | None = None
    baseline_commit: str | None = None
    now_commit: str | None = None
    changes: tuple[FieldChange, ...] | None = None

    @property
    def passed(self) -> bool:
        return not self.drifts

    @property
    def scenario_changed(self) -> bool:
        return None not in (self.baseline_sha256, self.now_sha256) and self.baseline_sha256 != self.now_sha256

    def reason(self) -> str | None:
        """The likely cause of a failing run's drift, without the run's name; None for a passing run."""
        if self.passed:
            return None
        first = self.drifts[0]
        if first.metric == "run":
            return (
                "missing: in the baseline, not among the runs given"
                if first.now == "missing"
                else ("extra: not in the baseline")
            )
        if self.scenario_changed:
            if self.changes is None:
                return (
                    f"scenario changed (sha256 {_short(self.baseline_sha256)} -> {_short(self.now_sha256)}; "
                    "which fields: the baseline holds no copy of its scenario)"
                )
            if not self.changes:
                then, now = _short(self.baseline_sha256), _short(self.now_sha256)
                return f"scenario hash changed (sha256 {then} -> {now}), none of its fields did"
            named = ", ".join(str(c) for c in self.changes[:SHOWN_FIELDS])
            more = len(self.changes) - SHOWN_FIELDS
            return f"scenario changed: {named}" + (
                f" and {_count(more, 'more field', 'more fields')}" if more > 0 else ""
            )
        if self.baseline_sha256 is None or self.now_sha256 is None:
            return "scenario unknown (no scenario hash in the provenance): the scenario, the code or the environment"
        return (
            "same scenario, so the code or the environment moved it "
            f"(baseline commit {self.baseline_commit or 'unknown'}, now {self.now_commit or 'unknown'})"
        )

    def effects(self, values: bool = True) -> str:
        """What moved, in a few words: the status, the divergence time, samples, how many values (if
        ``values``); nothing for a missing or an extra run."""
        if self.drifts and self.drifts[0].metric == "run":
            return ""
        parts = []
        for d in self.drifts:
            if d.metric in ("status", "diverged_at", "samples"):
                parts.append(f"{d.metric} {_cell(d.baseline)} -> {_cell(d.now)}")
        moved = sum(d.is_value for d in self.drifts)
        if values and moved:
            parts.append(_count(moved, "value moved", "values moved"))
        return "; ".join(parts)

    def cause(self) -> str | None:
        """The failing run's line: ``run: cause; what moved``; None for a passing run."""
        reason = self.reason()
        if reason is None:
            return None
        effects = self.effects()
        return f"{one_line(self.run)}: {reason}" + (f"; {effects}" if effects else "")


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

    @property
    def failed(self) -> tuple[RunCheck, ...]:
        return tuple(r for r in self.runs if not r.passed)

    def summary(self) -> str:
        """One line: what was compared and whether it passed."""
        t = self.tolerances
        compared = sum(r.compared for r in self.runs)
        name = one_line(self.baseline)
        if self.passed:
            return (
                f"ok: {len(self.runs)} runs, {compared} values within tolerance of {name} "
                f"(default rtol {t.rtol:g}, atol {t.atol:g})"
            )
        kinds = Counter(d.metric if d.metric in ("run", "status") else "value" for d in self.drifts)
        parts = [f"{len(self.failed)} of {_count(len(self.runs), 'run', 'runs')} differ from {name}"]
        words = {
            "value": ("value out of tolerance", "values out of tolerance"),
            "status": ("status change", "status changes"),
            "run": ("missing or extra run", "missing or extra runs"),
        }
        parts += [_count(kinds[k], *forms) for k, forms in words.items() if kinds[k]]
        return "FAIL: " + ", ".join(parts)

    def cause_lines(self, limit: int = 20) -> list[str]:
        """One line per failing run, the cause first (runs with the same cause share a line), at most
        ``limit`` lines, then how many more."""
        groups: dict[tuple[str, str], list[RunCheck]] = {}
        for run in self.failed:  # the same cause and the same status, time and sample changes: one line
            groups.setdefault((run.reason() or "", run.effects(values=False)), []).append(run)
        lines = []
        for (reason, effects), runs in groups.items():
            if len(runs) == 1:
                lines.append(runs[0].cause() or "")
                continue
            who = f"{one_line(runs[0].run)} and {_count(len(runs) - 1, 'more run', 'more runs')}"
            values = sum(d.is_value for r in runs for d in r.drifts)
            said = [effects] if effects else []
            said += [_count(values, "value moved", "values moved")] if values else []
            lines.append(f"{who}: {reason}" + (f"; {'; '.join(said)}" if said else ""))
        if len(lines) > limit:
            hidden = sum(len(runs) for runs in list(groups.values())[limit:])
            lines = [*lines[:limit], f"... and {_count(hidden, 'more failing run', 'more failing runs')}"]
        return lines


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def _status_text(status: str, diverged_at: float | None) -> str:
    return f"{status} at t={diverged_at:g} s" if diverged_at is not None else status


def _number(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _short(sha: str | None) -> str:
    return "unknown" if sha is None else one_line(sha[:12])


def _tolerance_text(rtol: float, atol: float) -> str:
    return f"rtol {rtol:g}, atol {atol:g}"


def _within(baseline: float, now: float, rtol: float, atol: float) -> bool:
    return math.isfinite(now) and abs(now - baseline) <= atol + rtol * abs(baseline)


def _excess(baseline: float | None, now: float | None, rtol: float, atol: float) -> float | None:
    if baseline is None or now is None or not math.isfinite(now):
        return None
    bound = atol + rtol * abs(baseline)
    return math.inf if bound == 0.0 else abs(now - baseline) / bound


def _compare_values(
    label: str, base: BaselineRun, now: Mapping[str, Any], t: Tolerances, cache: dict[tuple, tuple[float, float]]
) -> tuple[list[Drift], int]:
    drifts: list[Drift] = []
    compared = 0
    for metric in [m for m in METRICS if m in (base.metrics or {})]:  # what the baseline holds (LATER: maybe not)
        then_values = (base.metrics or {})[metric]
        now_values = now.get(metric) or {}
        for dof in [*then_values, *(d for d in now_values if d not in then_values)]:
            key = (label if label in t.runs else None, metric, dof)  # most runs share their tolerances
            if key not in cache:
                cache[key] = t.value(label, metric, dof)
            rtol, atol = cache[key]
            b, n = then_values.get(dof), now_values.get(dof)
            compared += 1
            if b is None or n is None or not _within(b, float(n), rtol, atol):
                excess = _excess(b, None if n is None else float(n), rtol, atol)
                drifts.append(Drift(label, metric, dof, b, n, _tolerance_text(rtol, atol), excess))
    return drifts, compared


def _check_run(
    label: str, base: BaselineRun, now: StoredRun, t: Tolerances, cache: dict[tuple, tuple[float, float]]
) -> RunCheck:
    m = now.metrics
    drifts: list[Drift] = []
    compared = 1
    if m["status"] != base.status:
        then, now_status = _status_text(base.status, base.diverged_at), _status_text(m["status"], m["diverged_at"])
        drifts.append(Drift(label, "status", "", then, now_status, "equal"))
    elif base.status == Status.OK:
        value_drifts, n = _compare_values(label, base, m, t, cache)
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


def _with_changes(run: RunCheck, baseline: Baseline, now: StoredRun, cache: dict[str, Any]) -> RunCheck:
    """``run`` with the fields of its scenario that changed since the baseline, when both documents are known
    (the run's ``scenario.yaml`` read once per hash)."""
    then = baseline.scenarios.fields(run.baseline_sha256)
    if then is None or run.now_sha256 is None:
        return run
    if run.now_sha256 not in cache:
        try:
            cache[run.now_sha256] = flatten(now.scenario_document())
        except SpacectlFileError:  # an unreadable scenario.yaml: the hashes alone say it changed
            cache[run.now_sha256] = None
    if cache[run.now_sha256] is None:
        return run
    key = (run.baseline_sha256, run.now_sha256)
    if key not in cache:
        cache[key] = field_changes(then, cache[run.now_sha256])
    return RunCheck(**{**run.__dict__, "changes": cache[key]})


def check(
    baseline: Baseline,
    runs: Iterable[StoredRun],
    *,
    name: str = "baseline",
    rtol: float | None = None,
    atol: float | None = None,
) -> CheckResult:
    """Check ``runs`` against ``baseline`` (``name``: how to call it in messages); ``rtol``/``atol`` replace
    the baseline's defaults (the per-metric, per-DOF and per-run settings still apply). A failing run whose
    scenario changed since the baseline carries the fields that changed.

    Raises ValueError if two runs have the same scenario and controller.
    """
    t = baseline.tolerances.with_defaults(rtol, atol)
    now: dict[str, StoredRun] = {}
    for run in runs:
        label = run_label(run)
        if label in now:
            raise ValueError(f"run {label} given twice ({now[label].path} and {run.path})")
        now[label] = run
    checks = []
    documents: dict[Any, Any] = {}
    tolerance_cache: dict[tuple, tuple[float, float]] = {}
    for label, base in baseline.runs.items():
        if label in now:
            checked = _check_run(label, base, now[label], t, tolerance_cache)
            if not checked.passed and checked.scenario_changed:
                checked = _with_changes(checked, baseline, now[label], documents)
            checks.append(checked)
        else:
            missing = Drift(label, "run", "", "present", "missing", "every baseline run")
            checks.append(RunCheck(label, (missing,), 0, baseline_sha256=base.provenance.scenario_sha256))
    for label in sorted(set(now) - set(baseline.runs)):
        extra = Drift(label, "run", "", "absent", "extra", "no run beyond the baseline")
        checks.append(RunCheck(label, (extra,), 0, now_sha256=now[label].provenance.get("scenario_sha256")))
    return CheckResult(name, t, tuple(checks))


# == renderers ============================================================================================

DRIFT_COLUMNS = ("run", "metric", "DOF", "baseline", "now", "relative change", "tolerance")
WORST = 5  # value rows per run in the text and Markdown tables, the worst first
TABLE_RUNS = 10  # runs in those tables


def _cell(value: float | str | None) -> str:
    if value is None:
        return "—"
    if _number(value):
        return f"{value:.6e}" if isinstance(value, float) else str(value)
    return one_line(str(value))


def drift_cells(drift: Drift) -> list[str]:
    """A drift as the cells of :data:`DRIFT_COLUMNS`."""
    rel = drift.relative_change
    rel_text = "" if rel is None else f"{rel:+.2e}"
    cells = [drift.run, drift.metric, drift.dof, _cell(drift.baseline), _cell(drift.now), rel_text, drift.tolerance]
    return [one_line(c) for c in cells]


def worst_values(run: RunCheck, n: int = WORST) -> tuple[list[Drift], int]:
    """The ``n`` value drifts of a run furthest out of tolerance (a missing value first), and how many more."""
    values = [d for d in run.drifts if d.is_value]
    values.sort(key=lambda d: -(math.inf if d.excess is None else d.excess))
    return values[:n], max(0, len(values) - n)


def _fit(text: str, width: int) -> str:
    """``text`` cut to ``width`` characters, the middle elided (names keep their start and end)."""
    if len(text) <= width:
        return text
    keep = width - 1
    return text[: (keep + 1) // 2] + "…" + text[len(text) - keep // 2 :]


def _excess_text(drift: Drift) -> str:
    if drift.excess is None:
        return "—"
    return "inf" if math.isinf(drift.excess) else f"{drift.excess:.1e}"


TEXT_COLUMNS = ("run", "metric", "DOF", "baseline", "now", "change", "x tol")


def render_text(result: CheckResult, width: int = 100) -> str:
    """The terminal output: on failure the cause of each failing run first (one line each, runs that share a
    cause together), then the worst values that moved (:data:`WORST` per run, :data:`TABLE_RUNS` runs, in
    ``width`` columns), then the summary; on success the summary alone."""
    if result.passed:
        return result.summary() + "\n"
    lines = [wrapped for cause in result.cause_lines() for wrapped in _wrap(cause, width)]
    rows: list[list[str]] = []
    notes: list[tuple[int, str]] = []
    tabled = [r for r in result.failed if any(d.is_value for d in r.drifts)]
    for run in tabled[:TABLE_RUNS]:
        shown, more = worst_values(run)
        for i, d in enumerate(shown):
            rel = d.relative_change
            change = "" if rel is None else f"{rel:+.2e}"
            rows.append([run.run if i == 0 else "", d.metric, d.dof, _cell(d.baseline), _cell(d.now), change])
            rows[-1].append(_excess_text(d))
        if more:
            notes.append((len(rows), f"(and {_count(more, 'more value', 'more values')} of {one_line(run.run)})"))
    if rows:
        lines += ["", *_text_table(rows, width, notes)]
        if len(tabled) > TABLE_RUNS:
            lines.append(f"(and {_count(len(tabled) - TABLE_RUNS, 'more run', 'more runs')} with values that moved)")
        lines.append("x tol: |now - baseline| over the tolerance; --format json lists every value")
    lines += ["", result.summary()]
    return "\n".join(lines) + "\n"


def _wrap(line: str, width: int) -> list[str]:
    """A cause line in ``width`` columns, its continuation indented: broken after a ``;`` where it can be
    (a field's ``before -> after`` stays whole), else between words."""
    out: list[str] = []
    for part in line.split("; "):
        joined = f"{out[-1]}; {part}" if out else part
        if out and len(joined) <= width:
            out[-1] = joined
        else:
            if out:
                out[-1] += ";"
            out += textwrap.wrap(
                part, width, initial_indent="    " if out else "", subsequent_indent="    ", break_on_hyphens=False
            ) or [""]
    return out


def _text_table(rows: list[list[str]], width: int, notes: list[tuple[int, str]]) -> list[str]:
    """Plain columns, two spaces apart, within ``width``: the name columns are cut (middle elided) to fit."""
    cells = [list(TEXT_COLUMNS), *([one_line(c) for c in row] for row in rows)]
    widths = [max(len(row[j]) for row in cells) for j in range(len(TEXT_COLUMNS))]
    names = (0, 2)  # run and DOF give way first, then the metric
    while sum(widths) + 2 * (len(widths) - 1) > width and any(widths[j] > 8 for j in (*names, 1)):
        j = max((*names, 1), key=lambda k: widths[k])
        widths[j] -= 1
    right = {3, 4, 5, 6}
    out = []
    note_at = dict(notes)
    for i, row in enumerate(cells):
        fitted = [_fit(c, w) for c, w in zip(row, widths, strict=True)]
        out.append(
            "  ".join(
                c.rjust(w) if j in right else c.ljust(w) for j, (c, w) in enumerate(zip(fitted, widths, strict=True))
            ).rstrip()
        )
        if i in note_at:
            out.append("  " + note_at[i])
    return out


def render_markdown(result: CheckResult) -> str:
    """A summary for a CI job to post: the verdict, the cause of each failing run, then the worst values
    that moved (as :func:`render_text`)."""
    lines = [f"### spacectl check: {'passed' if result.passed else 'FAILED'}", "", _md(result.summary()), ""]
    if not result.passed:
        lines += [f"- {_md(c)}" for c in result.cause_lines()]
        tabled = [r for r in result.failed if any(d.is_value for d in r.drifts)]
        if tabled:
            lines += ["", "| " + " | ".join(DRIFT_COLUMNS) + " |", "|" + "---|" * 3 + "---:|" * 3 + "---|"]
        for run in tabled[:TABLE_RUNS]:
            shown, more = worst_values(run)
            lines += ["| " + " | ".join(_md(c) for c in drift_cells(d)) + " |" for d in shown]
            if more:
                lines.append(f"| {_md(run.run)} | and {_count(more, 'more value', 'more values')} | | | | | |")
        if len(tabled) > TABLE_RUNS:
            lines.append(f"\n{_count(len(tabled) - TABLE_RUNS, 'more run', 'more runs')} with values that moved.")
        lines.append("")
    return "\n".join(lines)


def _md(text: str) -> str:
    return one_line(text).replace("|", "\\|")


_NOT_XML = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def xml_text(text: str) -> str:
    """``text`` with the characters XML 1.0 cannot hold (most control characters, even escaped; lone
    surrogates, U+FFFE, U+FFFF) written visibly as Python escapes (``\\x1b``)."""
    return _NOT_XML.sub(lambda m: m.group().encode("unicode_escape", "backslashreplace").decode("ascii"), text)


def _failure_message(run: RunCheck) -> str:
    first = run.drifts[0]
    if first.metric == "run":
        return f"{run.run}: {first.now} run ({'not in the baseline' if first.now == 'extra' else 'not given'})"
    shown = [d for d in run.drifts if not d.is_value] + worst_values(run, 3)[0]
    what = "; ".join(
        f"{d.metric}{'.' + d.dof if d.dof else ''}: {_cell(d.baseline)} -> {_cell(d.now)}" for d in shown[:3]
    )
    more = f" (and {len(run.drifts) - 3} more)" if len(run.drifts) > 3 else ""
    return f"{run.reason()}; {_count(len(run.drifts), 'difference', 'differences')} from the baseline: {what}{more}"


def render_junit(result: CheckResult) -> str:
    """JUnit XML: one test case per run (classname: its scenario), failing ones with the cause and the drifts
    as text; every name and text XML 1.0 can hold (:func:`xml_text`)."""
    suite = ET.Element(
        "testsuite",
        name="spacectl check",
        tests=str(len(result.runs)),
        failures=str(len(result.failed)),
        errors="0",
        skipped="0",
    )
    ET.SubElement(ET.SubElement(suite, "properties"), "property", name="baseline", value=xml_text(result.baseline))
    for run in result.runs:
        name = xml_text(run.run)
        case = ET.SubElement(suite, "testcase", classname=name.split("/")[0], name=name)
        if not run.passed:
            failure = ET.SubElement(case, "failure", message=xml_text(_failure_message(run)), type="drift")
            rows = ["\t".join(DRIFT_COLUMNS), *("\t".join(drift_cells(d)) for d in run.drifts)]
            cause = run.cause()
            failure.text = xml_text("\n".join([*([cause] if cause else []), *rows]))
    root = ET.Element("testsuites", name="spacectl check", tests=suite.get("tests", "0"))
    root.set("failures", suite.get("failures", "0"))
    root.append(suite)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def render_json(result: CheckResult) -> str:
    """The check as JSON: verdict, summary, effective tolerances, and per run its cause, the fields of its
    scenario that changed and every drift."""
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
                "changes": None
                if r.changes is None
                else [
                    {
                        "field": list(c.path),
                        "baseline": None if c.absent_then else c.baseline,
                        "now": None if c.absent_now else c.now,
                        "absent": "baseline" if c.absent_then else "now" if c.absent_now else None,
                        "fields": c.fields,
                    }
                    for c in r.changes
                ],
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
