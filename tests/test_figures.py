"""The report's figures as a reader compares them, inspected on the matplotlib objects before they become SVG:
controllers overlaid (a line per controller on each DOF group's axis, one colour per controller), legends
outside the axes, at least two labelled ticks on every log axis, units on every axis, equal axes and the
base box in a 3-D snapshot, the sweep report's panels and its sentence when nothing failed, byte-identical SVG
for the same input, and the unit of a swept field from the schema."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from spacectl.model.coordinates import configuration_names, coordinate_unit, dof_units
from spacectl.scenario.load import resolved_document
from spacectl.scenario.units import path_unit
from spacectl.views.report import sweep as sweep_report
from spacectl.views.report.figures import (
    controller_styles,
    delta_panels,
    dof_groups,
    log_ticks,
    pyplot,
    scenario_figures,
    scenario_panels,
)

REPO = Path(__file__).resolve().parents[1]
PLANAR_DOFS = ["base_x", "base_y", "base_yaw", "arm1_j1", "arm1_j2", "arm1_j3", "arm2_j1", "arm2_j2", "arm2_j3"]


# -- a scenario's runs, made up: the figures read only these ------------------------------------------


@dataclass
class FakeRun:
    controller: str
    status: str = "ok"
    diverged_at: float | None = None
    path: Path = field(default_factory=Path)

    @property
    def metrics(self) -> dict[str, Any]:
        return {"status": self.status, "diverged_at": self.diverged_at}


@dataclass
class FakeGroup:
    """What the figures read of a :class:`~spacectl.views.report.collect.ScenarioGroup`."""

    name: str
    runs: list[FakeRun]
    dofs: list[str]
    series: dict[str, pd.DataFrame]
    robot: Any = "robot not loaded (a test)"
    document: dict[str, Any] = field(default_factory=dict)

    @property
    def ok_runs(self) -> list[FakeRun]:
        return [r for r in self.runs if r.status == "ok"]

    def timeseries(self, run: FakeRun) -> pd.DataFrame:
        return self.series[run.controller]


def series(dofs: list[str], nq: int, scale: float, n: int = 401, seed: int = 0) -> pd.DataFrame:
    """A time series shaped as the store writes it: columns and units from model/coordinates.py."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, n)
    coords = configuration_names(dofs, nq)
    columns: dict[str, np.ndarray] = {"t": t}
    units = {"t": "s"}
    for prefix in ("q_d", "q"):
        for j, c in enumerate(coords):
            columns[f"{prefix}.{c}"] = np.sin(t + j) * 0.1 + (1.0 if c.endswith("qw") else 0.0)
            units[f"{prefix}.{c}"] = coordinate_unit(c)
    for prefix, unit in (("e", 0), ("F", 2)):
        for d in dofs:
            # errors within one decade, as a well-tuned controller's are: the case that had one labelled tick
            columns[f"{prefix}.{d}"] = scale * (1.0 + 0.5 * np.sin(3 * t + rng.uniform(0, 3)))
            units[f"{prefix}.{d}"] = dof_units(d)[unit]
    df = pd.DataFrame(columns)
    df.attrs["spacectl"] = {"dof_names": dofs, "configuration_names": coords, "units": units}
    return df


def planar_group(controllers: tuple[str, ...] = ("ctc", "ctc_smc", "tde_smc")) -> FakeGroup:
    runs = [FakeRun(c) for c in controllers]
    runs[-1] = FakeRun(controllers[-1], status="diverged", diverged_at=1.5)
    data = {c: series(PLANAR_DOFS, 9, 10.0 ** -(k + 3), seed=k) for k, c in enumerate(controllers)}
    return FakeGroup("study", runs, PLANAR_DOFS, data)


def axes_of(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


def labelled_ticks(axis) -> list[str]:
    """The tick labels a reader sees on an axis: drawn, non-empty, inside the view."""
    lo, hi = sorted(axis.get_view_interval())
    ticks = axis.get_major_ticks() + axis.get_minor_ticks()
    return [
        t.label1.get_text()
        for t in ticks
        if t.label1.get_visible() and t.label1.get_text() and lo * (1 - 1e-9) <= t.get_loc() <= hi * (1 + 1e-9)
    ]


def assert_readable(fig) -> None:
    """Legend outside every axes and inside the figure; two labelled ticks or more on each log axis; units."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends, "no legend"
    for legend in legends:
        lb = legend.get_window_extent(renderer)
        assert box.x0 - 1 <= lb.x0 and lb.x1 <= box.x1 + 1 and box.y0 - 1 <= lb.y0 and lb.y1 <= box.y1 + 1
        for ax in axes_of(fig):
            assert not lb.overlaps(ax.get_window_extent(renderer)), f"legend over the axes {ax.get_title()!r}"
    for ax in axes_of(fig):
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() == "log":
                assert len(labelled_ticks(axis)) >= 2, (ax.get_title(), labelled_ticks(axis))
        assert "[" in ax.get_xlabel() and ax.get_xlabel().endswith("]"), ax.get_xlabel()
        assert "[" in ax.get_ylabel() and ax.get_ylabel().endswith("]"), ax.get_ylabel()


# -- the tests ------------------------------------------------------------------------------------------


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    pyplot().close("all")


def test_dof_groups_have_one_unit_each() -> None:
    groups = dof_groups(PLANAR_DOFS, lambda d: dof_units(d)[0])
    assert [(g.label, g.unit) for g in groups] == [
        ("base position", "m"),
        ("base attitude", "rad"),
        ("arm1 joints", "rad"),
        ("arm2 joints", "rad"),
    ]
    units = {"arm1_j1": "rad", "arm1_j2": "m"}  # a revolute and a prismatic joint: never one axis
    split = dof_groups(["arm1_j1", "arm1_j2"], units.__getitem__)
    assert [(g.label, g.names) for g in split] == [
        ("arm1 joints (rad)", ("arm1_j1",)),
        ("arm1 joints (m)", ("arm1_j2",)),
    ]


def test_a_prismatic_joint_is_drawn_in_metres() -> None:
    """Units from the robot's joint types (model/coordinates.py), not the stored columns' (named by the DOF)."""
    import spacectl

    robot = spacectl.load_robot(REPO / "tests" / "data" / "robots" / "planar_prismatic.yaml")
    dofs = list(robot.dof_names)
    df = series(dofs, robot.nq, 1e-3)
    assert df.attrs["spacectl"]["units"]["e.arm_j2"] == "rad"  # what a name alone says
    group = FakeGroup("p", [FakeRun("ctc")], dofs, {"ctc": df}, robot=robot)
    name, _, panels = next(scenario_panels(group, controller_styles(["ctc"])))
    assert name == "error"
    labels = {g.label: axes_of(fig)[0].get_ylabel() for g, fig in panels}
    assert labels == {"base position": "|e| [m]", "base attitude": "|e| [rad]", "arm joints (rad)": "|e| [rad]",
                      "arm joints (m)": "|e| [m]"}  # fmt: skip
    assert [g.names for g, _ in panels][2:] == [("arm_j1", "arm_j3"), ("arm_j2",)]


def test_controllers_overlaid_one_line_each_in_their_colour() -> None:
    group = planar_group()
    styles = controller_styles(["a_first", "ctc", "ctc_smc", "tde_smc"])  # the report's, wider than the group
    by_name = {name: panels for name, _, panels in scenario_panels(group, styles)}
    assert by_name["snapshots"] == []  # no robot: no snapshot
    for name in ("error", "input"):
        assert [g.label for g, _ in by_name[name]] == ["base position", "base attitude", "arm1 joints", "arm2 joints"]
        for _, fig in by_name[name]:
            (ax,) = axes_of(fig)
            lines = [line for line in ax.get_lines() if not line.get_label().startswith("_")]
            assert len(lines) == len(group.runs)
            for line, run in zip(lines, group.runs, strict=True):
                assert line.get_label().startswith(run.controller)
                assert line.get_color() == styles[run.controller].color
            assert_readable(fig)
            pyplot().close(fig)
    for _, fig in by_name["reference"]:
        assert_readable(fig)
        pyplot().close(fig)
    assert len({s.color for s in styles.values()}) == len(styles)


def test_a_diverged_run_says_so_in_the_legend() -> None:
    _, _, panels = next(scenario_panels(planar_group(), controller_styles(["ctc", "ctc_smc", "tde_smc"])))
    texts = [t.get_text() for t in panels[0][1].legends[0].get_texts()]
    assert texts == ["ctc", "ctc_smc", "tde_smc: diverged at 1.5 s"]


@pytest.mark.parametrize("lo, hi", [(1.5e-3, 9e-3), (1.1e-3, 1.3e-3), (2e-4, 5e-3), (3e-6, 2.9e-6 * 9.5), (1e-9, 1e-2)])
def test_a_log_axis_has_two_labelled_ticks_however_narrow(lo: float, hi: float) -> None:
    fig, ax = pyplot().subplots()
    ax.plot([0, 1], [lo, hi])
    ax.set_yscale("log")
    ax.set_ylim(lo, hi)
    log_ticks(ax.yaxis)
    fig.canvas.draw()
    seen = labelled_ticks(ax.yaxis)
    assert len(seen) >= 2, seen
    a, b = ax.get_ylim()
    assert a <= lo * (1 + 1e-9) and b >= hi * (1 - 1e-9)  # widened at most, never cut
    pyplot().close(fig)


def test_case_d_panels_label_both_axes() -> None:
    """Fig. 13's layout, with errors from O(delta) over 0.5-4 ms: every panel two labelled ticks per axis."""
    deltas = [0.0005, 0.001, 0.002, 0.004]
    points = {f"tde_{k}": (d, {dof: 2e-6 * (1 + j / 9) * d / 0.0005 for j, dof in enumerate(PLANAR_DOFS)})
              for k, d in enumerate(deltas)}  # fmt: skip
    panels = delta_panels(points)
    assert len(panels) == 4
    for _, fig in panels:
        assert_readable(fig)
        (ax,) = axes_of(fig)
        assert labelled_ticks(ax.xaxis) == ["0.5", "1", "2", "4"]
        pyplot().close(fig)


def test_same_input_same_svg_bytes() -> None:
    a, _ = scenario_figures(planar_group(), "x_")
    b, _ = scenario_figures(planar_group(), "x_")
    assert [p.svg for f in a for p in f.panels] == [p.svg for f in b for p in f.panels]
    assert [p.name for f in a for p in f.panels][:2] == ["x_error_base_position", "x_error_base_attitude"]
    assert [f.name for f in a] == ["x_error", "x_input", "x_reference"]  # and a note for the snapshots


@pytest.mark.slow
def test_spatial_snapshot_equal_axes_and_the_base_box() -> None:
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    import spacectl
    from spacectl.views.report.figures import base_box

    robot = spacectl.load_robot(REPO / "scenarios" / "robots" / "spatial_three_arm.yaml")
    dofs = list(robot.dof_names)
    group = FakeGroup("sp", [FakeRun("tde_smc")], dofs, {"tde_smc": series(dofs, robot.nq, 1e-4)}, robot=robot)
    drawn = list(scenario_panels(group, controller_styles(["tde_smc"])))
    name, _, [(_, fig)] = drawn[-1]
    assert name == "snapshots"
    (ax,) = axes_of(fig)
    spans = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())])
    aspect = np.asarray(ax.get_box_aspect())
    assert np.allclose(aspect / aspect.max(), spans / spans.max())  # 1 m is as long on every axis
    boxes = [np.asarray(c._segments3d) for c in ax.collections if isinstance(c, Line3DCollection)]  # in 3-D
    assert len(boxes) == 5 and all(b.shape == (12, 2, 3) for b in boxes)  # the base at each instant
    half = base_box(robot)
    mounts = np.array([np.abs(arm.mount[:3, 3]) for arm in robot.description.arms]).max(axis=0)
    assert np.all(half >= mounts) and np.all(half > 0.0)  # the mounts on or in the box
    edges = boxes[0]
    lengths = sorted({round(float(np.linalg.norm(np.subtract(*e))), 6) for e in edges})
    assert lengths == sorted({round(float(side), 6) for side in 2 * half})  # its edges: the box's sides
    assert_readable_3d(fig)
    pyplot().close(fig)


def assert_readable_3d(fig) -> None:
    fig.canvas.draw()
    (ax,) = axes_of(fig)
    lb = fig.legends[0].get_window_extent()
    assert not lb.overlaps(ax.get_window_extent())
    assert [ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()] == ["x [m]", "y [m]", "z [m]"]


# -- the sweep report -----------------------------------------------------------------------------------


def sweep_frame(diverged: bool) -> pd.DataFrame:
    rows = []
    for s in range(6):
        for k, c in enumerate(("ctc_smc", "tde_smc")):
            row: dict[str, Any] = {
                "sample": f"s{s:04d}",
                "controller": c,
                "controllers.tde_smc.period": 0.001 * (1 + s % 2),
            }
            bad = diverged and s == 0 and c == "ctc_smc"
            row.update(status="diverged" if bad else "ok", diverged_at=0.1 if bad else None, error=None)
            values = {
                d: None if bad else 10.0 ** -(3 + k) * (1 + 0.1 * s + 0.05 * j) for j, d in enumerate(PLANAR_DOFS)
            }
            row.update({f"rms_error.{d}": v for d, v in values.items()})
            row["max_rms_error"] = None if bad else max(values.values())
            rows.append(row)
    frame = pd.DataFrame(rows)
    frame.attrs["axes"] = ["controllers.tde_smc.period"]
    return frame


def test_sweep_nothing_failed_is_a_sentence_not_an_empty_axis() -> None:
    controllers = ["ctc_smc", "tde_smc"]
    sentence = sweep_report.rate_panel(sweep_frame(diverged=False), controllers)
    assert sentence == "No run diverged or failed (12 runs of 2 controllers)."
    fig = sweep_report.rate_panel(sweep_frame(diverged=True), controllers)
    (ax,) = axes_of(fig)
    assert sum(p.get_height() for p in ax.patches) > 0.0
    fig.canvas.draw()
    assert not fig.legends[0].get_window_extent().overlaps(ax.get_window_extent())
    pyplot().close(fig)


def test_sweep_panels_units_legends_and_colours() -> None:
    controllers = ["ctc_smc", "tde_smc"]
    styles = controller_styles(controllers)
    frame = sweep_frame(diverged=True)
    boxes = sweep_report.box_panels(frame, controllers, styles)
    assert [g.unit for g, _ in boxes] == ["m", "rad", "rad", "rad"]
    for g, fig in boxes:
        (ax,) = axes_of(fig)
        assert ax.get_ylabel() == f"RMS error [{g.unit}]"
        assert [t.get_text() for t in ax.get_xticklabels()] == [n if n.startswith("base") else n[-2:] for n in g.names]
        faces = {tuple(np.round(p.get_facecolor()[:3], 3)) for p in ax.patches}
        assert len(faces) == len(controllers)
        assert_readable_sweep(fig)
    fig = sweep_report.axis_panel(frame, "controllers.tde_smc.period", "s", True, controllers, styles)
    (ax,) = axes_of(fig)
    assert ax.get_xlabel() == "controllers.tde_smc.period [s]"
    assert [line.get_color() for line in ax.get_lines()] == [styles[c].color for c in controllers]
    assert_readable_sweep(fig)
    unknown = sweep_report.axis_panel(frame, "controllers.tde_smc.period", None, True, controllers, styles)
    assert axes_of(unknown)[0].get_xlabel() == "controllers.tde_smc.period"  # no unit rather than a wrong one
    pyplot().close("all")


def assert_readable_sweep(fig) -> None:
    fig.canvas.draw()
    for ax in axes_of(fig):
        assert not fig.legends[0].get_window_extent().overlaps(ax.get_window_extent())
        if ax.get_yscale() == "log":
            assert len(labelled_ticks(ax.yaxis)) >= 2
    assert fig.texts == []  # no suptitle to collide with an axes title: the page's heading is HTML


def test_path_units_from_the_schema_or_none() -> None:
    doc = resolved_document(REPO / "scenarios" / "paper" / "case_c.yaml")
    assert path_unit("controllers.tde_smc.period", doc) == "s"
    assert path_unit("controllers.tde_smc.lambda", doc) == "1/s"
    assert path_unit("trajectory.duration", doc) == "s"
    assert path_unit("controllers.tde_smc.h_bar.2", doc) is None  # per DOF (kg, kg m^2): none for a path
    assert path_unit("simulation.max_error", doc) is None  # per DOF (m, rad)
    assert path_unit("controllers.no_such.period", doc) is None
    assert path_unit("payload.arm1.plant.com.0", doc) == "m"


def test_markdown_puts_a_figures_panels_on_one_line_and_its_caption_apart() -> None:
    """Panels side by side where the page is wide enough (inline images), the caption its own paragraph."""
    from spacectl.views.report.figures import Figure, Panel
    from spacectl.views.report.render import render

    figure = Figure("x", "A caption.", (Panel("x_a", "x: a", "<svg/>"), Panel("x_b", "x: b", "<svg/>")))
    text = render({"title": "t", "blocks": [figure], "figures": [figure], "version": "0"}, "md", "d", page="sweep")
    assert "![x: a](d/x_a.svg) ![x: b](d/x_b.svg)\n\n*A caption.*\n" in text
    html = render({"title": "t", "blocks": [figure], "figures": [figure], "version": "0"}, "html", page="sweep")
    assert html.count('<div class="panel" role="img" aria-label="x: ') == 2 and '<div class="panels">' in html


def test_a_branched_robot_is_drawn_as_its_tree() -> None:
    """A polyline per tip from the base CoM through the joints on its path (the fingers share the wrist's),
    ending at the tip; no link left out."""
    import spacectl
    from spacectl.views.report.figures import _arm_chains

    robot = spacectl.load_robot(REPO / "tests" / "data" / "robots" / "branched_spatial.yaml")
    q = np.zeros(robot.nq)
    q[6] = 1.0
    q[7:] = np.linspace(0.1, 0.7, robot.n_joints)
    base, _, chains = _arm_chains(robot, q)
    kin = robot.forward_kinematics(q)
    assert [len(c) for c in chains] == [6, 6, 4]  # base, shoulder, elbow, wrist, a finger, its tip; base, 2, tip
    np.testing.assert_array_equal(chains[0][:4], chains[1][:4])
    for chain, name in zip(chains, robot.tip_names, strict=True):
        np.testing.assert_array_equal(chain[0], base)
        np.testing.assert_array_equal(chain[-1], kin.tip(name)[1])
    drawn = {tuple(p) for c in chains for p in c[1:-1]}
    assert drawn == {tuple(p) for p in kin.joint_positions}
