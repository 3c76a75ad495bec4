"""Where each controller breaks down as the sensors' noise grows: the section of a sweep's report when one of
its axes is the grid ``sensors.noise_scale`` (a factor on every noise std of the scenario's ``sensors:``) and
the grid holds the noise-free level 0. With other axes beside it, each combination of their values is a
group of its own (a row per controller in each group, a panel per group in the figure): a controller's
runs across the noise levels at those values are compared with its noise-free run at those values.

The headline is computed from the stored rows, never typed in. Per controller, at each swept level s with an
ok run, the RMS error ratio r(s) = max_i RMS_i(s) / RMS_i(0) over the DOFs i (Eq. 43a, each DOF against its
own noise-free run, so that metres and radians are never compared; a DOF with RMS_i(0) = 0 is left out).
The doubling level is where r first reaches 2, linearly interpolated between the two swept levels that
bracket it, with the DOF that reached it; "not reached in the swept range" when no level does. A run that
diverged (its error beyond ``simulation.max_error``) before r reached 2 has doubled somewhere between the
level before it and its own, which is said as that interval (its value is not known to interpolate on).
Runs that failed, are missing or corrupt are left out (the bracket is between the levels that ran).
Chattering is given at the noise-free level and at s = 1 (the sensors as the scenario states them): the
input's total variation per second and its fraction of power above ``indicators.chattering_hz``, each the
max over the DOFs (``spacectl compare --metric input_tv`` has them per DOF).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ...sim.metrics import sci
from ...sim.result import Status
from .figures import DofGroup, Figure, Style, decades_axis, figure_of, labelled, law_of, new_panel
from .tables import Cell, Row, Table

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DOUBLING",
    "MAX_PANELS",
    "NOISE_AXIS",
    "Breakdown",
    "breakdown",
    "breakdowns",
    "doubling",
    "groups",
    "noise_blocks",
    "ratios",
]

NOISE_AXIS = "sensors.noise_scale"
"""The swept field the section is made for."""
DOUBLING = 2.0
"""The RMS error ratio the headline looks for."""
STATED = 1.0
"""The noise level of the sensors as the scenario states them."""


@dataclass(frozen=True)
class Breakdown:
    """Where one controller breaks down over the swept noise levels (see the module docstring)."""

    controller: str
    level: float | None  # the interpolated doubling level; None: not interpolated (see ``text``)
    dof: str | None  # the DOF whose ratio reached 2 first
    text: str  # the doubling level as the headline says it
    diverged_from: float | None  # the smallest swept level at which the run diverged
    max_ratio: float | None  # the largest ratio over the ok runs
    points: tuple[tuple[float, str, float | None, str | None], ...] = ()  # :func:`ratios`
    group: tuple[tuple[str, Any], ...] = ()  # the other axes' values of its runs, (path, value) in axis order

    def ratio_at(self, level: float) -> float | None:
        """r at a swept ``level`` (None: not swept, or its run not ok)."""
        return next((p[2] for p in self.points if p[0] == level), None)


def ratios(rows: pd.DataFrame, dofs: Sequence[str]) -> list[tuple[float, str, float | None, str | None]]:
    """(level, status, r(level), the DOF of the max) for one controller's rows, by level; r None where the run
    is not ok or there is no ok noise-free run."""
    rows = rows.sort_values(NOISE_AXIS)
    zero = rows[(rows[NOISE_AXIS] == 0.0) & (rows["status"] == Status.OK)]
    base = {d: float(zero.iloc[0][f"rms_error.{d}"]) for d in dofs} if len(zero) else {}
    base = {d: v for d, v in base.items() if v > 0.0 and math.isfinite(v)}
    out: list[tuple[float, str, float | None, str | None]] = []
    for row in rows.to_dict("records"):
        level, status = float(row[NOISE_AXIS]), str(row["status"])
        if status != Status.OK or not base:
            out.append((level, status, None, None))
            continue
        each = {d: float(row[f"rms_error.{d}"]) / v for d, v in base.items()}
        dof = max(each, key=lambda d: each[d])
        out.append((level, status, each[dof], dof))
    return out


def doubling(points: Sequence[tuple[float, str, float | None, str | None]]) -> tuple[float | None, str | None, str]:
    """The level at which r reaches :data:`DOUBLING` over ``points`` (:func:`ratios`, by level), the DOF that
    reached it and the headline's text."""
    known = [p for p in points if p[1] in (Status.OK, Status.DIVERGED)]
    if not known or known[0][0] != 0.0 or known[0][2] is None:
        what = "diverged" if known and known[0][0] == 0.0 else "not run"
        return None, None, f"no noise-free run to compare with (the level 0 run {what})"
    previous = known[0]
    for level, status, r, dof in known[1:]:
        if status == Status.DIVERGED:
            return None, None, f"between {previous[0]:g} and {level:g} (diverged at {level:g})"
        assert r is not None and previous[2] is not None
        if r >= DOUBLING:
            s0, r0 = previous[0], previous[2]
            at = s0 + (DOUBLING - r0) * (level - s0) / (r - r0)
            return at, dof, f"{sci(at)} ({dof})"
        previous = (level, status, r, dof)
    return None, None, f"not reached in the swept range (up to {known[-1][0]:g})"


def breakdown(
    controller: str, rows: pd.DataFrame, dofs: Sequence[str], group: tuple[tuple[str, Any], ...] = ()
) -> Breakdown:
    """One controller's :class:`Breakdown` from its rows of the sweep's summary (those of one ``group``)."""
    points = ratios(rows, dofs)
    level, dof, text = doubling(points)
    diverged = [p[0] for p in points if p[1] == Status.DIVERGED]
    ok = [p[2] for p in points if p[2] is not None]
    low, top = min(diverged, default=None), max(ok, default=None)
    return Breakdown(controller, level, dof, text, low, top, tuple(points), group)


def groups(frame: pd.DataFrame) -> list[tuple[tuple[str, Any], ...]]:
    """The combinations of the values of the axes other than :data:`NOISE_AXIS` (``frame.attrs["axes"]``), in
    the order of the runs; one empty group when the noise level is the only axis."""
    others = [a for a in frame.attrs.get("axes", ()) if a != NOISE_AXIS]
    if not others:
        return [()]
    seen = frame[others].drop_duplicates()
    return [tuple(zip(others, values, strict=True)) for values in seen.itertuples(index=False, name=None)]


def _rows(frame: pd.DataFrame, controller: str, group: tuple[tuple[str, Any], ...]) -> pd.DataFrame:
    """A controller's rows of one group."""
    mask = frame["controller"] == controller
    for path, value in group:
        mask &= frame[path] == value
    return frame[mask]


def breakdowns(frame: pd.DataFrame, controllers: Sequence[str]) -> list[Breakdown]:
    """Every controller's :class:`Breakdown` in each group of the other axes' values (:func:`groups`): the
    groups in the order of the runs, in each the controllers in ``controllers``' order."""
    dofs = [c.removeprefix("rms_error.") for c in frame.columns if c.startswith("rms_error.")]
    return [breakdown(c, _rows(frame, c, g), dofs, g) for g in groups(frame) for c in controllers]


def _value(value: Any) -> str:
    """A swept value as the tables and the panels' titles write it."""
    return f"{value:g}" if isinstance(value, float) else str(value)


def _group_text(group: tuple[tuple[str, Any], ...]) -> str:
    return ", ".join(f"{path} = {_value(value)}" for path, value in group)


def _at(rows: pd.DataFrame, level: float, column: str) -> str:
    """The column's value in the ok run at ``level``, as the tables write it; what became of it otherwise."""
    at = rows[rows[NOISE_AXIS] == level]
    if at.empty:
        return "not swept"
    row = at.iloc[0]
    if row["status"] != Status.OK:
        return str(row["status"])
    value = row.get(column)
    return "" if value is None or value != value else sci(float(value))


def _ratio_cell(b: Breakdown, runs: pd.DataFrame) -> str:
    """r at level 1, or what became of its run ("" for an ok run with no noise-free run to compare with)."""
    r = b.ratio_at(STATED)
    if r is not None:
        return sci(r)
    at = runs[runs[NOISE_AXIS] == STATED]
    status = "not swept" if at.empty else str(at.iloc[0]["status"])
    return "" if status == Status.OK else status


def _kind(document: Mapping[str, Any], controller: str) -> tuple[str, str]:
    """A controller's type and sampling period (ms) from a stored sample's resolved scenario."""
    spec = (document.get("controllers") or {}).get(controller) or {}
    period = spec.get("period")
    return str(spec.get("type", "")), "" if period is None else f"{1e3 * float(period):g}"


def _labels(b: Breakdown, document: Mapping[str, Any]) -> list[str]:
    """A row's labels: the controller, its type and period, then its group's values."""
    return [b.controller, *_kind(document, b.controller), *(_value(v) for _, v in b.group)]


def _tables(frame: pd.DataFrame, found: list[Breakdown], document: Mapping[str, Any]) -> list[Table]:
    labels = ["controller", "type", "period [ms]", *(path for path, _ in found[0].group)]
    rows = []
    for b in found:
        runs = _rows(frame, b.controller, b.group)
        cells = [
            b.text,
            "none in the swept range" if b.diverged_from is None else f"{b.diverged_from:g}",
            _at(runs, 0.0, "max_rms_error"),
            _at(runs, STATED, "max_rms_error"),
            _ratio_cell(b, runs),
        ]
        rows.append(Row(_labels(b, document), [Cell(c) for c in cells]))
    heads = ["RMS error doubles at (first DOF)", "diverges from", "max RMS error, noise-free", "max RMS error at 1"]
    heads.append("RMS error ratio at 1")
    caption = (
        "The noise level (the factor on every noise std of the sensors) at which the RMS error ratio, max over the "
        "DOFs of RMS_i(s) / RMS_i(0) (Eq. 43a), reaches 2, interpolated linearly between the swept levels that "
        "bracket it; the smallest swept level at which the run diverged; the largest RMS error over the DOFs "
        "(m or rad) without noise and at the sensors as the scenario states them (level 1); the ratio at level 1."
    )
    where = Table("Where each controller breaks down", caption, labels, heads, rows, "noise-breakdown")
    rows = []
    for b in found:
        runs = _rows(frame, b.controller, b.group)
        cells = [_at(runs, s, c) for c in ("max_input_tv", "max_input_hf_power") for s in (0.0, STATED)]
        rows.append(Row(_labels(b, document), [Cell(c) for c in cells]))
    heads = ["input TV/s, noise-free", "input TV/s at 1", "HF power fraction, noise-free", "HF power fraction at 1"]
    caption = (
        "Chattering at each controller's settings (the paper's gains; the periods as listed): the total variation of "
        "the applied input per second (N/s or N m/s) and the fraction of its power above indicators.chattering_hz, "
        "each the max over the DOFs, without noise and at the sensors as the scenario states them (level 1)."
    )
    return [where, Table("Chattering at the paper's settings", caption, labels, heads, rows, "noise-chattering")]


def _ratio_panel(found: list[Breakdown], styles: Mapping[str, Style], title: str):
    """One group's panel of :func:`_ratio_figure`, or None when no run of it has a ratio."""
    drawn = [b for b in found if any(p[2] is not None for p in b.points)]
    if not drawn:
        return None
    fig, ax = new_panel([b.controller for b in drawn])
    decades_axis(ax, [p[0] for b in found for p in b.points])
    top = max(p[2] for b in drawn for p in b.points if p[2] is not None)
    for b in drawn:
        style = styles[b.controller]
        ok = [(p[0], p[2]) for p in b.points if p[2] is not None]
        ax.plot(*zip(*ok, strict=True), marker=style.marker, markersize=3.5, color=style.color,
                linestyle=style.linestyle, label=b.controller)  # fmt: skip
        crosses = [p[0] for p in b.points if p[1] == Status.DIVERGED]
        if crosses:
            ax.plot(crosses, [top * 3.0] * len(crosses), marker="x", linestyle="none", color=style.color)
    ax.axhline(DOUBLING, color="#444444", linewidth=0.8, linestyle=":")
    ax.set_yscale("log")
    return labelled(fig, ax, title, f"{NOISE_AXIS} [1]", "max_i RMS_i(s) / RMS_i(0) [1]")


MAX_PANELS = 12
"""The most groups of the other axes' values the ratio figure draws, a panel each (the tables list them all)."""


def _ratio_figure(found: list[Breakdown], styles: Mapping[str, Style]) -> Figure | None:
    """The ratio r(s) per controller against the noise level (symlog: 0 at the left, decades beyond), the
    doubling line, and a cross at each level where a run diverged; a panel per group of the other axes'
    values (the first :data:`MAX_PANELS`)."""
    title = "RMS error ratio against the noise level"
    by_group = {b.group: [] for b in found}
    for b in found:
        by_group[b.group].append(b)
    panels = []
    for i, (group, members) in enumerate(list(by_group.items())[:MAX_PANELS]):
        fig = _ratio_panel(members, styles, f"{title}, {_group_text(group)}" if group else title)
        if fig is not None:
            panels.append((DofGroup(f"g{i}", _group_text(group), (), "1") if group else None, fig))
    if not panels:
        return None
    caption = (
        "The RMS error ratio max_i RMS_i(s) / RMS_i(0) over the DOFs against the noise level s, per controller "
        "(each law a hue, its periods in shades, each controller its own marker); the dotted line is the "
        "doubling, a cross above the curves a level at which the run diverged."
    )
    if len(by_group) > 1:
        shown = min(len(by_group), MAX_PANELS)
        caption += f" A panel per combination of the other axes' values ({shown} of {len(by_group)} drawn)."
    return figure_of("noise_ratio", caption, panels, title)


def noise_blocks(
    frame: pd.DataFrame, man: Mapping[str, Any], document: Mapping[str, Any], styles: Mapping[str, Style]
) -> list[Table | Figure | str]:
    """The section for a sweep with :data:`NOISE_AXIS` among its axes, a grid that holds 0; none for any other
    sweep."""
    values = (man.get("grid") or {}).get(NOISE_AXIS)
    if NOISE_AXIS not in frame.attrs.get("axes", ()) or not values or 0.0 not in values:
        return []  # the section compares each controller with its noise-free run
    found = breakdowns(frame, list(man["controllers"]))
    place = {g: i for i, g in enumerate(dict.fromkeys(b.group for b in found))}
    found.sort(key=lambda b: (place[b.group], *law_of(document, b.controller)))  # a law's periods together
    blocks: list[Table | Figure | str] = [
        "Noise: the swept field sensors.noise_scale multiplies every noise std of the scenario's sensors "
        "(quantisation and the velocity's difference and filter stay as they are); 0 is the noise-free run each "
        "controller is compared with"
        + (", at the same values of the other axes (a row per controller of each)." if found[0].group else "."),
        *_tables(frame, found, document),
    ]
    figure = _ratio_figure(found, styles)
    if figure is not None:
        blocks.append(figure)
    return blocks
