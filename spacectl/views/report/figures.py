"""The report's figures, drawn with matplotlib (Agg, no display) into SVG text.

A :class:`Figure` is a caption over one or more panels, each its own small SVG (:data:`PANEL_WIDTH` inches
wide), which the page lays out as many to a row as its width holds: one at a phone's width, three at 1280 px.
Per scenario: the tracking error |e| against time on a log scale and the inputs F against time, one panel per
DOF group (base position, base attitude, each arm's joints: one unit each) with the controllers overlaid (the
Euclidean norm over the group's DOFs, one line per controller, a controller's colour the same in every figure
of a report: :func:`controller_styles`; a sweep's report, :func:`law_styles`: a hue per law, its periods in
shades, a marker per controller); each law signal (``sig.<name>``) the same way, over the runs whose
law writes it (a 0/1 flag as the mean over the group's DOFs); the reference joint trajectories (Fig. 8 style),
one panel per group; snapshots of the robot from forward kinematics of the stored q(t) (Fig. 9 style, grasp
targets marked; planar robots in the plane, spatial ones in a 3-D projection with equal axes and the base
drawn as a box). For the paper's Case D, RMS error against the sampling period, log-log (Fig. 13). Every axis
carries its unit (the stored time series' units, which :mod:`spacectl.model.coordinates` names), legends sit
above the axes, never over the curves, and a log axis has at least two labelled ticks (:func:`log_ticks`).
Long series are decimated (min/max per bucket, so peaks survive). The SVG is deterministic: fixed hash salt,
no date, text kept as text.
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...sim.result import SIGNAL_PREFIX, Status

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.axis import Axis
    from matplotlib.figure import Figure as MplFigure

    from ...model.robot import Robot
    from ...store.runs import StoredRun
    from .collect import ScenarioGroup

__all__ = [
    "BUCKETS",
    "PANEL_WIDTH",
    "DofGroup",
    "Figure",
    "Panel",
    "Style",
    "base_box",
    "column_units",
    "controller_styles",
    "decades_axis",
    "decimate",
    "delta_figure",
    "delta_panels",
    "dof_groups",
    "figure_of",
    "joint_arms",
    "labelled",
    "law_of",
    "law_styles",
    "legend_above",
    "log_ticks",
    "new_panel",
    "plain_log_labels",
    "power_label",
    "pyplot",
    "scenario_figures",
    "scenario_panels",
    "short_name",
    "to_svg",
]

BUCKETS = 300  # points per plotted line: 2 per bucket
DECIMALS = 2  # places of a point (1/72 in) kept in the SVG's coordinates: 1/7200 in, far below a pixel
# the attributes that hold coordinates (a transform only as a translation or rotation: never a scale)
_GEOMETRY = re.compile(r' (d|x|y|width|height|transform)="((?:(?!scale|matrix)[^"])*)"')
_NUMBER = re.compile(rf"-?\d+\.\d{{{DECIMALS + 1},}}")
PANEL_WIDTH = 4.2  # inches (403 px): shown about at its size in a phone's column, three to a row at 1280 px
PANEL_HEIGHT = 2.3  # inches of the axes' part of a panel, below its legend
_STYLE = {
    "svg.hashsalt": "spacectl",
    "svg.fonttype": "none",
    "font.size": 8.5,
    "axes.grid": True,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "lines.linewidth": 1.0,
    "legend.fontsize": 7.5,
    "legend.frameon": False,
    "axes.titlesize": 8.5,
    "axes.titlelocation": "left",
    "figure.dpi": 100.0,
}
# tab10, then the same hues dashed: a controller's line is told apart from ten others
_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22")
_COLOURS += ("#17becf",)
_DASHES = ("-", "--", ":", "-.")
# a law type's hue, its periods in shades from dark (the shortest) to light: blues, oranges, greens, reds,
# purples, greys (ColorBrewer's sequential palettes, a step apart)
_FAMILIES = (
    ("#08519c", "#4292c6", "#9ecae1"),
    ("#a63603", "#f16913", "#fdae6b"),
    ("#006d2c", "#41ab5d", "#a1d99b"),
    ("#a50f15", "#ef3b2c", "#fc9272"),
    ("#54278f", "#807dba", "#bcbddc"),
    ("#252525", "#737373", "#bdbdbd"),
)
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">", "h", "p")


@dataclass(frozen=True)
class Panel:
    """One SVG of a figure: its file-name stem, a title (the image's alt text) and the SVG document."""

    name: str
    title: str
    svg: str

    @property
    def inline_svg(self) -> str:
        """The ``<svg>`` element alone, for embedding in HTML."""
        return self.svg[self.svg.index("<svg") :]


@dataclass(frozen=True)
class Figure:
    """A rendered figure: a name, a caption and its panels (one or more SVG documents)."""

    name: str
    caption: str
    panels: tuple[Panel, ...]


@dataclass(frozen=True)
class Style:
    """How a controller is drawn in every figure of a report."""

    color: str
    linestyle: str = "-"
    marker: str = "o"


def controller_styles(names: Iterable[str]) -> dict[str, Style]:
    """One style per controller name, in sorted order: the ten tab10 colours, then the same dashed."""
    ordered = sorted(set(names))
    return {
        n: Style(_COLOURS[i % len(_COLOURS)], _DASHES[(i // len(_COLOURS)) % len(_DASHES)])
        for i, n in enumerate(ordered)
    }


def law_of(document: Mapping[str, Any], controller: str) -> tuple[str, float]:
    """A controller's law type and sampling period (s) in a resolved scenario ``document``: its name and
    infinity where the document does not say."""
    spec = (document.get("controllers") or {}).get(controller) or {}
    period = spec.get("period")
    return str(spec.get("type") or controller), math.inf if period is None else float(period)


def law_styles(names: Iterable[str], document: Mapping[str, Any]) -> dict[str, Style]:
    """One style per controller of a resolved scenario ``document``, by its law and period: each law type
    (sorted) a hue, its controllers (by period, shortest first, then name) that hue's shades, and every
    controller its own marker; past the shades of a hue, or the markers, the same again dashed. A
    controller the document does not type is a law of its own. Every (law, period) is thus told apart by
    its colour and its marker, in every figure given these styles."""
    ordered = sorted(set(names), key=lambda n: (*law_of(document, n), n))
    types = sorted({law_of(document, n)[0] for n in ordered})
    styles, shade = {}, dict.fromkeys(types, 0)
    for i, n in enumerate(ordered):
        t = law_of(document, n)[0]
        family = _FAMILIES[types.index(t) % len(_FAMILIES)]
        k, shade[t] = shade[t], shade[t] + 1
        again = k // len(family) + i // len(_MARKERS) + types.index(t) // len(_FAMILIES)
        styles[n] = Style(family[k % len(family)], _DASHES[again % len(_DASHES)], _MARKERS[i % len(_MARKERS)])
    return styles


def pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update(_STYLE)
    return plt


def _rounded(match: re.Match[str]) -> str:
    text = f"{float(match.group(0)):.{DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if text == "-0" else text


def to_svg(fig: MplFigure) -> str:
    """The figure as an SVG document: no date, ids from the fixed hash salt, and the coordinates of paths
    and placements rounded to ``DECIMALS`` places of a point (matplotlib writes six), a third less text,
    and a change at round-off level that moves no drawn point changes no byte."""
    plt = pyplot()
    out = io.StringIO()
    fig.savefig(out, format="svg", metadata={"Date": None})
    plt.close(fig)
    svg = re.sub(r"\n\s*\n", "\n", out.getvalue())
    return _GEOMETRY.sub(lambda m: f' {m.group(1)}="{_NUMBER.sub(_rounded, m.group(2))}"', svg)


# -- layout ------------------------------------------------------------------------------------------

_LEGEND_ROW = 0.17  # inches per row of legend entries
_TITLE = 0.26  # inches for an axes title


def _legend_rows(labels: Sequence[str], width: float) -> tuple[int, int]:
    """(columns, rows) of a legend of ``labels`` across ``width`` inches (entries of the longest's width)."""
    if not labels:
        return 1, 0
    entry = 0.45 + 0.056 * max(len(s) for s in labels)  # the line sample and the text at 7.5 pt
    cols = max(1, min(len(labels), int((width - 0.2) // entry)))
    return cols, -(-len(labels) // cols)


def new_panel(labels: Sequence[str], width: float = PANEL_WIDTH, height: float = PANEL_HEIGHT, **kw):
    """A figure of one axes, with room above it for an axes title and a legend of ``labels`` (fixed
    margins in inches: a tight or constrained layout costs more than the drawing itself)."""
    plt = pyplot()
    _, rows = _legend_rows(labels, width)
    top = 0.08 + rows * _LEGEND_ROW + _TITLE
    bottom, left = 0.45, 0.92
    fig = plt.figure(figsize=(width, height + top))
    ax = fig.add_subplot(**kw)
    fig.subplots_adjust(
        left=left / width, right=1 - 0.12 / width, bottom=bottom / (height + top), top=1 - top / (height + top)
    )
    return fig, ax


def legend_above(
    fig: MplFigure, ax: Axes, handles: Sequence | None = None, labels: Sequence[str] | None = None
) -> None:
    """The legend in the room :func:`new_panel` left above the axes' title: never over the curves."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    width, height = fig.get_size_inches()
    cols, _ = _legend_rows(list(labels or []), width)
    fig.legend(handles, labels, loc="upper left", bbox_to_anchor=(0.06 / width, 1 - 0.04 / height), ncol=cols,
               borderaxespad=0.0, handlelength=1.6, columnspacing=1.0, borderpad=0.0)  # fmt: skip


def labelled(fig: MplFigure, ax: Axes, title: str, xlabel: str, ylabel: str, **legend) -> MplFigure:
    """The panel with its title, axis labels (each with its unit) and its legend above the axes."""
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    legend_above(fig, ax, **legend)
    return fig


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def power_label(x: float, _pos: int | None = None) -> str:
    """A tick at ``x`` as matplotlib's scientific log labels read (``10⁻³``, ``2×10⁻³``, ``0``), in plain text
    with Unicode superscripts: no mathtext to parse and lay out per label (the cost of a report's figures)."""
    if x == 0.0 or not math.isfinite(x):
        return "0" if x == 0.0 else ""
    sign, x = ("\u2212", -x) if x < 0.0 else ("", x)
    exponent = math.floor(math.log10(x) + 1e-9)
    coefficient = round(x / 10.0**exponent)
    if coefficient >= 10:
        exponent, coefficient = exponent + 1, 1
    power = "10" + str(exponent).translate(_SUPERSCRIPT)
    return sign + (power if coefficient == 1 else f"{coefficient}\u00d7{power}")


def plain_log_labels(axis: Axis) -> None:
    """A log (or symlog) ``axis`` labelled by :func:`power_label`, its minor ticks unlabelled (as matplotlib
    leaves them over a decade or more)."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    axis.set_major_formatter(FuncFormatter(power_label))
    axis.set_minor_formatter(NullFormatter())


def log_ticks(axis: Axis) -> None:
    """At least two labelled ticks on a log ``axis``: decades when its view holds two or more; else
    1-2-5 (or 1..9) times the decades; else the view widened to the ticks around it. Labelled in plain text
    (:func:`power_label`)."""
    from matplotlib.ticker import LogLocator, NullLocator

    lo, hi = sorted(axis.get_view_interval())
    if not (lo > 0.0 and np.isfinite(hi)):
        return
    plain_log_labels(axis)
    if math.floor(math.log10(hi)) - math.ceil(math.log10(lo)) >= 1:
        return  # two decades or more: matplotlib's own locator places them
    subs = (1.0, 2.0, 5.0) if hi / lo >= 5.0 else tuple(float(s) for s in range(1, 10))
    ticks = [s * 10.0**k for k in range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 2) for s in subs]
    inside = [t for t in ticks if lo * (1 - 1e-9) <= t <= hi * (1 + 1e-9)]
    if len(inside) < 2:
        below = max(t for t in ticks if t <= lo)
        above = min(t for t in ticks if t >= hi)
        if len(inside) == 1:  # one side is enough: the one that widens the view less
            below, above = (below, hi) if lo / below < above / hi else (lo, above)
        getattr(axis.axes, f"set_{axis.axis_name}lim")(below, above)
    axis.set_major_locator(LogLocator(base=10.0, subs=subs))
    axis.set_minor_locator(NullLocator())


def decades_axis(ax: Axes, x: Sequence[float]) -> None:
    """A swept field of values >= 0 spanning two decades or more on a log x axis (symlog when it holds 0:
    linear up to its smallest positive value, so that 0 is drawn); else the linear axis is kept."""
    values = np.asarray(x, dtype=float)
    positive = values[values > 0.0]
    if (values < 0.0).any() or not positive.size or positive.max() < 100.0 * positive.min():
        return
    if (values == 0.0).any():
        ax.set_xscale("symlog", linthresh=float(positive.min()), linscale=0.5)
    else:
        ax.set_xscale("log")
    plain_log_labels(ax.xaxis)


def decimate(t: np.ndarray, y: np.ndarray, buckets: int = BUCKETS) -> tuple[np.ndarray, np.ndarray]:
    """At most 2 * ``buckets`` points of y(t): the minimum and the maximum of each bucket of equal length,
    in time order (non-finite samples are skipped)."""
    n = len(t)
    if n <= 2 * buckets:
        return t, y
    size = -(-n // buckets)
    rows = -(-n // size)
    padded = np.full(rows * size, np.nan)
    padded[:n] = y
    block = padded.reshape(rows, size)
    finite = np.isfinite(block)
    present = finite.any(axis=1)
    lo = np.where(finite, block, np.inf).argmin(axis=1)
    hi = np.where(finite, block, -np.inf).argmax(axis=1)
    start = np.arange(rows) * size
    idx = np.unique(np.concatenate([(start + lo)[present], (start + hi)[present]]))
    return t[idx], y[idx]


# -- DOF groups --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DofGroup:
    """DOFs (or configuration coordinates) drawn on one axis: ``key`` names its file, ``label`` its title."""

    key: str
    label: str
    names: tuple[str, ...]
    unit: str


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


def dof_groups(
    names: Sequence[str], unit: Callable[[str], str], arms: Mapping[str, str] | None = None
) -> list[DofGroup]:
    """The names grouped so that each group has one unit: the base's position, its attitude, then each
    arm's joints; an arm whose joints have two units (revolute and prismatic) is split. ``arms`` maps a
    joint's DOF name to its arm (:func:`joint_arms`); without it, a name ``<arm>_j<i>`` names its arm and
    any other joint falls in one group, ``joints``."""
    found: dict[tuple[str, str], list[str]] = {}
    for name in names:
        u = unit(name)
        base = "base position" if u == "m" else "base attitude"
        part = base if name.startswith("base_") else _arm_of(name, arms)
        found.setdefault((part, u), []).append(name)
    parts = [part for part, _ in found]
    groups = []
    for (part, u), members in found.items():
        label = part if part.startswith("base ") or part == _JOINTS else f"{part} joints"
        label = label if parts.count(part) == 1 else f"{label} ({u})"
        groups.append(DofGroup(_slug(label), label, tuple(members), u))
    return groups


_JOINTS = "joints"
_NUMBERED = re.compile(r"^(?P<arm>.+)_j(?P<i>[0-9]+)$")


def _arm_of(name: str, arms: Mapping[str, str] | None) -> str:
    if arms and name in arms:
        return arms[name]
    numbered = _NUMBERED.match(name)
    return numbered["arm"] if numbered else _JOINTS


def joint_arms(robot: Robot) -> dict[str, str]:
    """Each joint's DOF name -> the name of the arm it belongs to (a file's joint names need not say)."""
    return {
        robot.dof_names[i]: arm
        for arm in robot.arm_names
        for i in range(robot.arm_dofs(arm).start, robot.arm_dofs(arm).stop)
    }


def short_name(name: str, arms: Mapping[str, str] | None = None) -> str:
    """A DOF's name in its group's legend: an arm's numbered joints by number (``j2``), a named joint without
    its arm's prefix (``ur5_elbow_joint`` in arm ``ur5``: ``elbow_joint``), the base's in full."""
    if name.startswith("base_"):
        return name
    arm = _arm_of(name, arms)
    numbered = _NUMBERED.match(name)
    if numbered and numbered["arm"] == arm:
        return "j" + numbered["i"]
    return name.removeprefix(f"{arm}_") if arm != _JOINTS else name


def _unit_label(names: Sequence[str], units: dict[str, str]) -> str:
    return ", ".join(dict.fromkeys(units.get(n, "?") for n in names))


# -- per scenario ------------------------------------------------------------------------------------

Drawn = tuple[str, str, list[tuple[DofGroup | None, "MplFigure"]]]
"""(name, caption, [(the DOF group of a panel or None, its matplotlib figure)])."""


_UNIT_OF_PREFIX = {"q": 0, "q_d": 0, "e": 0, "dq": 1, "dq_d": 1, "F": 2}  # the index in dof_units' triple


def _group_arms(group: ScenarioGroup) -> dict[str, str]:
    """The arm of each joint of the group's robot (none when the robot does not load: names then tell)."""
    return {} if isinstance(group.robot, str) else joint_arms(group.robot)


def column_units(group: ScenarioGroup, df: pd.DataFrame) -> dict[str, str]:
    """The unit of each column of a run's time series: as stored, and for an arm joint from the robot's joint
    types when the robot loads (:attr:`~spacectl.model.robot.Robot.dof_units`; a run stored before runs
    carried them named units by the DOF's name alone, rad for a prismatic joint)."""
    units = dict(df.attrs["spacectl"].get("units", {}))
    robot = group.robot
    if isinstance(robot, str):
        return units
    for name in robot.dof_names[robot.n_base :]:
        for prefix, k in _UNIT_OF_PREFIX.items():
            units[f"{prefix}.{name}"] = robot.dof_units[name][k]
    return units


def _run_label(run: StoredRun) -> str:
    at = run.metrics.get("diverged_at")
    if run.status == Status.OK or at is None:
        return run.controller if run.status == Status.OK else f"{run.controller} ({run.status})"
    return f"{run.controller}: diverged at {at:.3g} s"


def _time_panels(
    group: ScenarioGroup, styles: dict[str, Style], prefix: str, what: str, log: bool, runs: Sequence[StoredRun] = (),
    mean: bool = False,
) -> list:  # fmt: skip
    """One panel per DOF group: the norm of ``prefix`` over the group's DOFs against time (``mean``: their
    mean), a line per run (of ``runs``, default every run of the group)."""
    series = [(run, group.timeseries(run)) for run in runs or group.runs]
    units = column_units(group, series[0][1])
    labels = [_run_label(run) for run, _ in series]
    panels = []
    for g in dof_groups(group.dofs, lambda d: units.get(f"e.{d}", "?"), _group_arms(group)):
        fig, ax = new_panel(labels)
        for (run, df), label in zip(series, labels, strict=True):
            t = df["t"].to_numpy()
            columns = [df[f"{prefix}.{d}"].to_numpy() for d in g.names]
            y = sum(columns) / len(columns) if mean else np.sqrt(sum(c**2 for c in columns))
            if log:
                y = np.where(y > 0.0, y, np.nan)
            style = styles[run.controller]
            ax.plot(*decimate(t, y), color=style.color, linestyle=style.linestyle, label=label)
            if run.status != Status.OK and run.metrics.get("diverged_at") is not None:
                ax.axvline(run.metrics["diverged_at"], color=style.color, linewidth=0.7, linestyle=":")
        if log:
            ax.set_yscale("log")
            bottom, top = ax.get_ylim()
            ax.set_ylim(bottom=max(bottom, top * 1e-7))  # round-off dips would set the scale
            log_ticks(ax.yaxis)
        ylabel = f"{what} [{_unit_label([f'{prefix}.{d}' for d in g.names], units)}]"
        panels.append((g, labelled(fig, ax, g.label, f"t [{units.get('t', 's')}]", ylabel)))
    return panels


def signal_names(group: ScenarioGroup) -> dict[str, list[StoredRun]]:
    """The law signals of the group's runs (:mod:`spacectl.control.signals`), each with the runs that have it,
    in the order the runs declare them."""
    found: dict[str, list[StoredRun]] = {}
    for run in group.runs:
        for sig in group.timeseries(run).attrs["spacectl"].get("signals", ()):
            found.setdefault(sig["name"], []).append(run)
    return found


def _signal_panels(group: ScenarioGroup, styles: dict[str, Style], name: str, runs: list[StoredRun]) -> list:
    """A law signal against time, the runs that have it overlaid: per DOF group the norm over its DOFs (a
    dimensionless flag: their mean, the share of the group's DOFs where it is 1), a scalar in one panel."""
    column = f"{SIGNAL_PREFIX}{name}"
    first = group.timeseries(runs[0])
    if column not in first.columns:
        mean = all(first.attrs["spacectl"]["units"].get(c) == "1" for c in first.columns if c.startswith(f"{column}."))
        return _time_panels(group, styles, column, f"mean {name}" if mean else f"|{name}|", False, runs, mean)
    fig, ax = new_panel([_run_label(run) for run in runs])
    for run in runs:
        df = group.timeseries(run)
        style = styles[run.controller]
        t, y = df["t"].to_numpy(), df[column].to_numpy()
        ax.plot(*decimate(t, y), color=style.color, linestyle=style.linestyle, label=_run_label(run))
    unit = first.attrs["spacectl"]["units"].get(column, "?")
    return [
        (None, labelled(fig, ax, name, f"t [{first.attrs['spacectl']['units'].get('t', 's')}]", f"{name} [{unit}]"))
    ]


def _reference_panels(group: ScenarioGroup, run: StoredRun) -> list:
    df = group.timeseries(run)
    meta = df.attrs["spacectl"]
    units = column_units(group, df)
    t = df["t"].to_numpy()
    panels = []
    arms = _group_arms(group)
    for g in dof_groups(meta.get("configuration_names", group.dofs), lambda c: units.get(f"q_d.{c}", "?"), arms):
        labels = [short_name(c, arms) for c in g.names]
        fig, ax = new_panel(labels)
        shades = pyplot().get_cmap("viridis")(np.linspace(0.0, 0.8, len(g.names)))
        for coord, label, shade in zip(g.names, labels, shades, strict=True):
            ax.plot(*decimate(t, df[f"q_d.{coord}"].to_numpy()), color=shade, label=label)
        ylabel = f"q_d [{_unit_label([f'q_d.{c}' for c in g.names], units)}]"
        panels.append((g, labelled(fig, ax, f"reference: {g.label}", f"t [{units.get('t', 's')}]", ylabel)))
    return panels


def _configuration(df: pd.DataFrame, prefix: str, i: int) -> np.ndarray:
    names = df.attrs["spacectl"]["configuration_names"]
    return np.array([df[f"{prefix}.{c}"].iat[i] for c in names], dtype=float)


def _arm_chains(robot: Robot, q: np.ndarray):
    """The base (CoM, rotation) and the robot's tree as polylines from forward kinematics: per tip, the base
    CoM -> the joints on its path (each link from its parent's joint) -> the tip, then any branch that ends
    without a tip, base CoM -> its joints."""
    kin = robot.forward_kinematics(q)
    base = kin.body_origins[0]
    parent = robot.model.parent
    chains, drawn = [], set()
    for name in robot.tip_names:
        bodies = [int(d) - robot.n_base + 1 for d in robot.tip_dofs(name)]
        drawn.update(bodies)
        chains.append(np.array([base, *kin.body_origins[bodies], kin.tip(name)[1]]))
    for leaf in sorted(set(range(1, len(parent))) - set(parent.tolist()) - drawn):
        path = [leaf]
        while parent[path[-1]] > 0:
            path.append(int(parent[path[-1]]))
        chains.append(np.array([base, *kin.body_origins[path[::-1]]]))
    return base, kin.body_rotations[0], chains


def _targets(group: ScenarioGroup, robot: Robot, df: pd.DataFrame) -> list[np.ndarray]:
    """The grasp targets: each tip's goal from the scenario (by tip name; an arm's name for its sole tip),
    else the tip at the final reference."""
    goals = (group.document.get("trajectory") or {}).get("goals") or {}
    final = robot.forward_kinematics(_configuration(df, "q_d", len(df) - 1))
    out = []
    for name in robot.tip_names:
        tip = (goals.get(name) or {}).get("tip")
        out.append(np.array(tip, dtype=float) if tip is not None else final.tip(name)[1])
    return out


def _base_outline(base: np.ndarray, chains: list[np.ndarray]) -> np.ndarray:
    """A planar base drawn as the hull of the mount points and their mirror images through the CoM."""
    mounts = list(dict.fromkeys(tuple(chain[1][:2]) for chain in chains))  # a joint shared by paths once
    points = np.array([*mounts, *(2 * base[:2] - np.array(m) for m in mounts)])
    centre = points.mean(axis=0)
    order = np.argsort(np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0]))
    return points[order]


def base_box(robot: Robot) -> np.ndarray:
    """Half the sides of a spatial base's box, in its frame: enough to hold every arm's mount, and at least
    the uniform box of the base's mass and inertia (a_k^2 = 6 (tr I - 2 I_kk) / m)."""
    base = robot.description.base
    inertia = np.asarray(base.inertia, dtype=float)
    uniform = 0.5 * np.sqrt(np.maximum(6.0 * (np.trace(inertia) - 2.0 * np.diag(inertia)) / base.mass, 0.0))
    mounts = np.array([np.abs(arm.mount[:3, 3]) for arm in robot.description.arms])
    return np.maximum(uniform, mounts.max(axis=0))


_CORNERS = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if np.abs(_CORNERS[a] - _CORNERS[b]).sum() == 2]


def _box_corners(centre: np.ndarray, rotation: np.ndarray, half: np.ndarray) -> np.ndarray:
    return centre + (_CORNERS * half) @ rotation.T


def _snapshot_panel(group: ScenarioGroup, run: StoredRun, instants: int = 5) -> MplFigure | None:
    robot = group.robot
    if isinstance(robot, str):
        return None
    plt = pyplot()
    df = group.timeseries(run)
    n = len(df)
    picks = sorted({round(k * (n - 1) / (instants - 1)) for k in range(instants)})
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(picks)))
    spatial = robot.kind == "spatial"
    labels = [f"t = {df['t'].iat[i]:.3g} s" for i in picks] + ["grasp targets"]
    fig, ax = new_panel(labels, PANEL_WIDTH, 3.8, **({"projection": "3d"} if spatial else {}))
    dims = 3 if spatial else 2
    half = base_box(robot) if spatial else None
    every = []
    for colour, i, label in zip(colours, picks, labels, strict=False):
        base, rotation, chains = _arm_chains(robot, _configuration(df, "q", i))
        if half is not None:
            from mpl_toolkits.mplot3d.art3d import Line3DCollection

            corners = _box_corners(base, rotation, half)
            ax.add_collection3d(Line3DCollection([corners[[a, b]] for a, b in _EDGES], colors=[colour], linewidths=0.7))
            every.append(corners)
        else:
            outline = _base_outline(base, chains)
            ax.fill(outline[:, 0], outline[:, 1], color=colour, alpha=0.15, linewidth=0)
            ax.plot(*np.vstack([outline, outline[:1]]).T, color=colour, linewidth=0.8)
        for k, chain in enumerate(chains):
            ax.plot(*chain[:, :dims].T, color=colour, marker="o", markersize=2.5, label=label if k == 0 else None)
            every.append(chain[:, :dims])
    targets = np.array([p[:dims] for p in _targets(group, robot, df)])
    ax.scatter(*targets.T, marker="x", color="crimson", s=40, label="grasp targets", zorder=5)
    every.append(targets)
    pts = np.vstack(every)
    if spatial:  # equal axes: the same margin on each, the box's sides as the limits' spans
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.05 * max(float((hi - lo).max()), 1e-3)
        lo, hi = lo - pad, hi + pad
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(hi - lo, zoom=0.92)
        ax.set_zlabel("z [m]")
        width, _ = fig.get_size_inches()
        fig.subplots_adjust(left=0.0, right=1 - 0.25 / width, bottom=0.0)  # a 3-D axes labels outside its box
    else:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{run.controller}: the robot at {len(picks)} instants")
    legend_above(fig, ax)
    return fig


def scenario_panels(group: ScenarioGroup, styles: dict[str, Style]) -> Iterator[Drawn]:
    """The figures of one scenario as matplotlib figures (each panel with its DOF group), one figure at a
    time (drawn when asked for: a caller turns each into SVG, which closes it, before the next is made); a
    figure that cannot be drawn is ("<name>", why, [])."""
    reference_run = (group.ok_runs or group.runs)[0]
    yield ("error", "Tracking error |e| against time, log scale: the Euclidean norm over each group's DOFs, one"
           " line per controller.", _time_panels(group, styles, "e", "|e|", log=True))  # fmt: skip
    yield ("input", "Inputs |F| against time: the Euclidean norm over each group's DOFs, one line per controller.",
           _time_panels(group, styles, "F", "|F|", log=False))  # fmt: skip
    for name, runs in signal_names(group).items():
        caption = (f"The law signal {name} against time ({SIGNAL_PREFIX}{name} in the time series), the"
                   f" controllers that write it overlaid: {', '.join(r.controller for r in runs)}.")  # fmt: skip
        yield f"signal_{name}", caption, _signal_panels(group, styles, name, runs)
    yield "reference", "Reference trajectories q_d(t) (as Fig. 8).", _reference_panels(group, reference_run)
    snapshot = _snapshot_panel(group, reference_run)
    if snapshot is None:
        yield "snapshots", f"snapshots: not drawn ({group.robot})", []
    else:
        caption = (f"The robot from forward kinematics of the stored q(t) of {reference_run.controller}, grasp"
                   " targets marked (as Fig. 9).")  # fmt: skip
        yield "snapshots", caption, [(None, snapshot)]


def figure_of(name: str, caption: str, panels: Sequence[tuple[DofGroup | None, MplFigure]], title: str) -> Figure:
    """The panels as SVG: one is ``<name>``, several ``<name>_<group>``."""
    out = []
    for g, fig in panels:
        stem = name if len(panels) == 1 or g is None else f"{name}_{g.key}"
        out.append(Panel(stem, f"{title}: {g.label}" if g is not None else title, to_svg(fig)))
    return Figure(name, caption, tuple(out))


def scenario_figures(group: ScenarioGroup, prefix: str, styles: dict[str, Style] | None = None):
    """The figures of one scenario (``styles``: the report's, else this scenario's controllers') and notes
    on any that could not be drawn."""
    styles = styles or controller_styles(r.controller for r in group.runs)
    figures, notes = [], []
    for name, caption, panels in scenario_panels(group, styles):
        if panels:
            figures.append(figure_of(f"{prefix}{name}", caption, panels, f"{group.name} {name}"))
        else:
            notes.append(caption)
    return figures, notes


def delta_figure(points: dict[str, tuple[float, dict[str, float]]], name: str) -> Figure | None:
    """RMS error per DOF against the sampling period delta, log-log (Fig. 13), one panel per DOF group;
    ``points``: controller -> (delta in s, RMS error per DOF). A dashed line of slope 1 shows O(delta)."""
    if len(points) < 2:
        return None
    caption = "RMS tracking error against the sampling period delta, log-log, one panel per DOF group (as Fig. 13)."
    return figure_of(name, caption, delta_panels(points), "Case D")


def delta_panels(points: dict[str, tuple[float, dict[str, float]]]) -> list[tuple[DofGroup, MplFigure]]:
    """:func:`delta_figure`'s panels as matplotlib figures."""
    from matplotlib.ticker import FixedLocator, NullLocator

    from ...model.coordinates import dof_units

    ordered = sorted(points.values(), key=lambda p: p[0])
    deltas = np.array([p[0] for p in ordered]) * 1e3
    panels = []
    for g in dof_groups(list(ordered[0][1]), lambda d: dof_units(d)[0]):
        labels = [short_name(d) for d in g.names] + ["slope 1"]
        fig, ax = new_panel(labels)
        shades = pyplot().get_cmap("viridis")(np.linspace(0.0, 0.8, len(g.names)))
        for dof, label, shade in zip(g.names, labels, shades, strict=False):
            ax.plot(deltas, [p[1][dof] for p in ordered], marker="o", markersize=3, color=shade, label=label)
        top = max(p[1][d] for p in ordered for d in g.names)
        ax.plot(deltas, top * deltas / deltas[-1], color="gray", linestyle="--", linewidth=0.8, label="slope 1")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_locator(FixedLocator(deltas))
        ax.xaxis.set_major_formatter(lambda x, _pos: f"{x:g}")
        ax.xaxis.set_minor_locator(NullLocator())
        log_ticks(ax.yaxis)
        panels.append((g, labelled(fig, ax, f"Case D, TDE-SMC: {g.label}", "delta [ms]", f"RMS error [{g.unit}]")))
    return panels
