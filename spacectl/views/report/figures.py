"""The report's figures, drawn with matplotlib (Agg, no display) into SVG text.

Per scenario: the tracking error |e| against time on a log scale (one row of panels per controller, the DOFs
grouped base / each arm), the inputs against time, the reference joint trajectories (Fig. 8 style) and
snapshots of the robot from forward kinematics of the stored q(t) (Fig. 9 style, grasp targets marked;
planar robots in the plane, spatial ones in a 3-D projection). For the paper's Case D, RMS error against the
sampling period, log-log (Fig. 13). Long series are decimated (min/max per bucket, so peaks survive).
The SVG is deterministic: fixed hash salt, no date, text kept as text.
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...sim.result import Status

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure as MplFigure

    from ...model.robot import Robot
    from ...store.runs import StoredRun
    from .collect import ScenarioGroup

__all__ = ["BUCKETS", "Figure", "decimate", "delta_figure", "dof_groups", "pyplot", "scenario_figures", "to_svg"]

BUCKETS = 300  # points per plotted line: 2 per bucket
DECIMALS = 2  # places of a point (1/72 in) kept in the SVG's coordinates: 1/7200 in, far below a pixel
# the attributes that hold coordinates (a transform only as a translation or rotation: never a scale)
_GEOMETRY = re.compile(r' (d|x|y|width|height|transform)="((?:(?!scale|matrix)[^"])*)"')
_NUMBER = re.compile(rf"-?\d+\.\d{{{DECIMALS + 1},}}")
WIDTH = 9.0  # inches
_STYLE = {
    "svg.hashsalt": "spacectl",
    "svg.fonttype": "none",
    "font.size": 8.0,
    "axes.grid": True,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "lines.linewidth": 0.9,
    "legend.fontsize": 7.0,
    "legend.frameon": True,
    "legend.framealpha": 0.75,
    "legend.edgecolor": "none",
    "axes.titlesize": 8.5,
    "figure.dpi": 100.0,
}


@dataclass(frozen=True)
class Figure:
    """A rendered figure: a file-name stem, a caption and the SVG document."""

    name: str
    caption: str
    svg: str

    @property
    def inline_svg(self) -> str:
        """The ``<svg>`` element alone, for embedding in HTML."""
        return self.svg[self.svg.index("<svg") :]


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


def _adjust(fig: MplFigure, rows: int = 1) -> None:
    """Fixed margins in inches (a tight layout costs more than the drawing itself)."""
    width, height = fig.get_size_inches()
    fig.subplots_adjust(
        left=0.85 / width,
        right=1 - 0.1 / width,
        bottom=0.45 / height,
        top=1 - 0.3 / height,
        wspace=0.42,
        hspace=0.55 if rows > 1 else 0.2,
    )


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


def dof_groups(names: Sequence[str]) -> dict[str, list[str]]:
    """DOF (or coordinate) names grouped: ``base`` first, then one group per arm (``<arm>_j<i>``)."""
    groups: dict[str, list[str]] = {}
    for name in names:
        group = "base" if name.startswith("base_") else name.rsplit("_j", 1)[0]
        groups.setdefault(group, []).append(name)
    return groups


def _unit_label(names: Sequence[str], units: dict[str, str]) -> str:
    found = list(dict.fromkeys(units.get(n, "?") for n in names))
    return ", ".join(found)


def _time_panels(group: ScenarioGroup, runs: list[StoredRun], prefix: str, what: str, log: bool) -> MplFigure | None:
    plt = pyplot()
    if not runs:
        return None
    dof_sets = dof_groups(group.dofs)
    fig, axes = plt.subplots(
        len(runs), len(dof_sets), figsize=(WIDTH, 1.9 * len(runs) + 0.4), squeeze=False, sharex=True
    )
    for r, run in enumerate(runs):
        df = group.timeseries(run)
        units = df.attrs["spacectl"].get("units", {})
        t = df["t"].to_numpy()
        for c, (name, dofs) in enumerate(dof_sets.items()):
            ax = axes[r][c]
            for dof in dofs:
                y = df[f"{prefix}.{dof}"].to_numpy()
                if log:
                    y = np.abs(y)
                    y = np.where(y > 0.0, y, np.nan)
                tt, yy = decimate(t, y)
                ax.plot(tt, yy, label=dof.removeprefix(f"{name}_") if name != "base" else dof)
            if log:
                ax.set_yscale("log")
                top = ax.get_ylim()[1]
                ax.set_ylim(bottom=max(ax.get_ylim()[0], top * 1e-7))  # round-off dips would set the scale
            if run.status != Status.OK and run.metrics.get("diverged_at") is not None:
                ax.axvline(run.metrics["diverged_at"], color="crimson", linewidth=0.8, linestyle="--")
            status = "" if run.status == Status.OK else f", diverged at t = {run.metrics.get('diverged_at'):.4g} s"
            ax.set_title(f"{run.controller}: {name}{status}")
            ax.set_ylabel(f"{what} [{_unit_label([f'{prefix}.{d}' for d in dofs], units)}]")
            if r == len(runs) - 1:
                ax.set_xlabel("t [s]")
            ax.legend(loc="upper right", ncol=2 if len(dofs) > 4 else 1)
    _adjust(fig, len(runs))
    return fig


def _reference_figure(group: ScenarioGroup, run: StoredRun) -> MplFigure:
    plt = pyplot()
    df = group.timeseries(run)
    meta = df.attrs["spacectl"]
    coords = dof_groups(meta.get("configuration_names", group.dofs))
    fig, axes = plt.subplots(1, len(coords), figsize=(WIDTH, 2.4), squeeze=False)
    t = df["t"].to_numpy()
    for c, (name, names) in enumerate(coords.items()):
        ax = axes[0][c]
        for coord in names:
            tt, yy = decimate(t, df[f"q_d.{coord}"].to_numpy())
            ax.plot(tt, yy, label=coord.removeprefix(f"{name}_") if name != "base" else coord)
        ax.set_title(f"reference {name}")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"q_d [{_unit_label([f'q_d.{n}' for n in names], meta.get('units', {}))}]")
        ax.legend(loc="upper right", ncol=2 if len(names) > 4 else 1)
    _adjust(fig)
    return fig


def _configuration(df: pd.DataFrame, prefix: str, i: int) -> np.ndarray:
    names = df.attrs["spacectl"]["configuration_names"]
    return np.array([df[f"{prefix}.{c}"].iat[i] for c in names], dtype=float)


def _arm_chains(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """The base CoM and, per arm, the points base CoM -> joints -> tip, from forward kinematics."""
    kin = robot.forward_kinematics(q)
    base = kin.body_origins[0]
    chains = []
    for arm in robot.arm_names:
        dofs = robot.arm_dofs(arm)
        joints = [kin.body_origins[1 + d - robot.n_base] for d in range(dofs.start, dofs.stop)]
        chains.append(np.array([base, *joints, kin.tip(arm)[1]]))
    return base, chains


def _targets(group: ScenarioGroup, robot: Robot, df: pd.DataFrame) -> list[np.ndarray]:
    """The grasp targets: each arm's goal tip from the scenario, else the tip at the final reference."""
    goals = (group.document.get("trajectory") or {}).get("goals") or {}
    final = robot.forward_kinematics(_configuration(df, "q_d", len(df) - 1))
    out = []
    for arm in robot.arm_names:
        tip = (goals.get(arm) or {}).get("tip")
        out.append(np.array(tip, dtype=float) if tip is not None else final.tip(arm)[1])
    return out


def _base_outline(base: np.ndarray, chains: list[np.ndarray]) -> np.ndarray:
    """A planar base drawn as the hull of the mount points and their mirror images through the CoM."""
    mounts = [chain[1][:2] for chain in chains]
    points = np.array([*mounts, *(2 * base[:2] - m for m in mounts)])
    centre = points.mean(axis=0)
    order = np.argsort(np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0]))
    return points[order]


def _snapshot_figure(group: ScenarioGroup, run: StoredRun, instants: int = 5) -> MplFigure | None:
    robot = group.robot
    if isinstance(robot, str):
        return None
    plt = pyplot()
    df = group.timeseries(run)
    n = len(df)
    picks = sorted({round(k * (n - 1) / (instants - 1)) for k in range(instants)})
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(picks)))
    spatial = robot.kind == "spatial"
    fig = plt.figure(figsize=(WIDTH * 0.66, 4.6))
    ax = fig.add_subplot(projection="3d") if spatial else fig.add_subplot()
    dims = 3 if spatial else 2
    every = []
    for colour, i in zip(colours, picks, strict=True):
        base, chains = _arm_chains(robot, _configuration(df, "q", i))
        label = f"t = {df['t'].iat[i]:.3g} s"
        if not spatial:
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
    if spatial:
        span = np.maximum(np.ptp(pts, axis=0), 1e-3)
        ax.set_box_aspect(span)
        ax.set_zlabel("z [m]")
    else:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{run.controller}: the robot at {len(picks)} instants (q from the stored run)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.subplots_adjust(left=0.1, right=0.75, bottom=0.1, top=0.93)
    return fig


def scenario_figures(group: ScenarioGroup, prefix: str) -> tuple[list[Figure], list[str]]:
    """The figures of one scenario and notes on any that could not be drawn."""
    runs = group.runs
    reference_run = (group.ok_runs or runs)[0]
    out, notes = [], []
    drawn = [
        ("error", "Tracking error |e| against time, log scale, per controller (DOFs grouped base / arm).",
         _time_panels(group, runs, "e", "|e|", log=True)),
        ("input", "Inputs F against time, per controller.", _time_panels(group, runs, "F", "F", log=False)),
        ("reference", "Reference trajectories q_d(t) (as Fig. 8).", _reference_figure(group, reference_run)),
        ("snapshots", f"The robot from forward kinematics of the stored q(t) of {reference_run.controller}, "
         "grasp targets marked (as Fig. 9).", _snapshot_figure(group, reference_run)),
    ]  # fmt: skip
    for name, caption, fig in drawn:
        if fig is None:
            notes.append(f"{name}: not drawn ({group.robot if isinstance(group.robot, str) else 'no runs'})")
            continue
        out.append(Figure(f"{prefix}{name}", caption, to_svg(fig)))
    return out, notes


def delta_figure(points: dict[str, tuple[float, dict[str, float]]], name: str) -> Figure | None:
    """RMS error per DOF against the sampling period delta, log-log (Fig. 13); ``points``: controller ->
    (delta in s, RMS error per DOF). A dashed line of slope 1 shows O(delta)."""
    if len(points) < 2:
        return None
    plt = pyplot()
    ordered = sorted(points.values(), key=lambda p: p[0])
    deltas = np.array([p[0] for p in ordered]) * 1e3
    dofs = list(ordered[0][1])
    fig, axes = plt.subplots(1, 2, figsize=(WIDTH, 3.2), squeeze=False)
    for ax, (title, names) in zip(axes[0], (("base", dofs[:3]), ("arm joints", dofs[3:])), strict=True):
        for dof in names:
            ax.plot(deltas, [p[1][dof] for p in ordered], marker="o", markersize=3, label=dof)
        top = max(p[1][d] for p in ordered for d in names)
        ax.plot(deltas, top * deltas / deltas[-1], color="gray", linestyle="--", linewidth=0.8, label="slope 1")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(deltas, labels=[f"{d:g}" for d in deltas])
        ax.minorticks_off()
        ax.set_xlabel("delta [ms]")
        ax.set_ylabel("RMS error [m, rad]" if title == "base" else "RMS error [rad]")
        ax.set_title(f"Case D, TDE-SMC: {title}")
        ax.legend(loc="upper left", ncol=2)  # the lines rise to the right: the upper left is free
    _adjust(fig)
    return Figure(name, "RMS tracking error against the sampling period delta, log-log (as Fig. 13).", to_svg(fig))
