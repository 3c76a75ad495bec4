"""A sweep at scale: the report's figures whose cost does not grow with the runs (the same numbers as pandas
gives, a box plot's outliers thinned, log ticks in plain text), the columns it reads, and what a sweep's
parent keeps of each run (no metrics: the dataset's rows hold them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.ticker import LogFormatterSciNotation
from test_figures import PLANAR_DOFS, axes_of, labelled_ticks

from spacectl.run.execute import run_sweep
from spacectl.run.executors import ThreadExecutor
from spacectl.run.expand import load_sweep
from spacectl.sim.result import Status
from spacectl.store.sweep_summary import SUMMARY_COLUMNS, summary_frame
from spacectl.views.report import sweep as sweep_report
from spacectl.views.report.figures import controller_styles, log_ticks, power_label, pyplot

REPO = Path(__file__).resolve().parents[1]
MASS = "plant.links.arm1.3.mass"
CONTROLLERS = ["ctc_smc", "tde_smc"]


def many_runs(n: int, seed: int = 0) -> pd.DataFrame:
    """A sweep's table of ``n`` samples x two controllers: a drawn axis, lognormal RMS errors (outliers
    by the thousand), one run in 50 diverged."""
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame(
        {
            "sample": np.repeat([f"s{i:06d}" for i in range(n)], 2),
            "controller": CONTROLLERS * n,
            MASS: np.repeat(rng.uniform(10.0, 16.0, n), 2),
        }
    )
    diverged = rng.random(2 * n) < 0.02
    frame["status"] = np.where(diverged, Status.DIVERGED.value, Status.OK.value)
    for j, d in enumerate(PLANAR_DOFS):
        frame[f"rms_error.{d}"] = np.where(diverged, np.nan, rng.lognormal(-6.0 - j, 1.0, 2 * n))
    frame["max_rms_error"] = frame[[f"rms_error.{d}" for d in PLANAR_DOFS]].max(axis=1)
    frame.attrs["axes"] = [MASS]
    return frame


def test_a_box_plot_of_many_runs_is_matplotlibs_with_its_outliers_thinned() -> None:
    frame = many_runs(20_000)
    panels = sweep_report.box_panels(frame, CONTROLLERS, controller_styles(CONTROLLERS))
    ok = frame[frame["status"] == Status.OK]
    for g, fig in panels:
        (ax,) = axes_of(fig)
        figure, reference = pyplot().subplots()
        for c in CONTROLLERS:
            data = [ok.loc[ok["controller"] == c, f"rms_error.{d}"].to_numpy() for d in g.names]
            whole = reference.boxplot(data)  # what matplotlib's own boxplot draws of every run
            for k, d in enumerate(g.names):
                drawn = [line for line in ax.get_lines() if line.get_marker() not in ("", "None", None)]
                medians = [line for line in ax.get_lines() if line in _medians(ax)]
                assert any(np.allclose(m.get_ydata(), whole["medians"][k].get_ydata(), rtol=0) for m in medians), d
                every = whole["fliers"][k].get_ydata()
                shown = next(line.get_ydata() for line in drawn if np.isin(every.max(), line.get_ydata()))
                assert len(every) > 1000 and len(shown) < len(every) / 4  # thinned
                assert set(shown) <= set(every) and shown.min() == every.min() and shown.max() == every.max()
                height = np.log10(ax.get_ylim()[1] / ax.get_ylim()[0])
                apart = np.abs(np.log10(every)[:, None] - np.log10(shown)[None, :]).min(axis=1)
                assert apart.max() <= height / sweep_report.FLIER_STEPS  # each within a thousandth of one drawn
        pyplot().close(figure)
        pyplot().close(fig)


def _medians(ax) -> list:
    """The level lines of a box plot (medians and caps): two points, no marker."""
    return [
        line
        for line in ax.get_lines()
        if len(line.get_ydata()) == 2
        and line.get_ydata()[0] == line.get_ydata()[1]
        and line.get_marker() in ("", "None")
    ]


def test_a_drawn_axis_band_is_the_median_and_quartiles_pandas_gives() -> None:
    frame = many_runs(5_000, seed=1)
    fig = sweep_report.axis_panel(frame, MASS, "kg", False, CONTROLLERS, controller_styles(CONTROLLERS))
    (ax,) = axes_of(fig)
    ok = frame[(frame["status"] == Status.OK)]
    for line, c in zip(ax.get_lines(), CONTROLLERS, strict=True):
        runs = ok[ok["controller"] == c]
        edges = np.quantile(runs[MASS], np.linspace(0.0, 1.0, 11))  # ten bins of equal counts,
        edges[-1] = np.inf  # each [a, b) and the last [a, max]
        bins = pd.cut(runs[MASS], edges, right=False, labels=False)
        by = runs.groupby(bins)
        assert np.allclose(line.get_xdata(), by[MASS].median(), rtol=1e-12)
        assert np.allclose(line.get_ydata(), by["max_rms_error"].median(), rtol=1e-12)
    pyplot().close(fig)


@pytest.mark.parametrize("x", [1e-3, 2e-3, 5e-4, 1.0, 10.0, 3e5, 7e-12, 0.999999999e-2])
def test_a_log_tick_reads_as_matplotlibs_in_plain_text(x: float) -> None:
    fig, ax = pyplot().subplots()
    ax.set_yscale("log")
    ax.set_ylim(1e-13, 1e6)
    mathtext = LogFormatterSciNotation(labelOnlyBase=False, minor_thresholds=(np.inf, np.inf))
    mathtext.set_axis(ax.yaxis)
    expected = mathtext(x).removeprefix("$\\mathdefault{").removesuffix("}$")
    expected = expected.replace("\\times", "\u00d7").replace("^{", "^").replace("}", "")
    base, _, power = expected.partition("^")
    superscripts = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")
    assert power_label(x) == base + power.translate(superscripts)
    log_ticks(ax.yaxis)
    fig.canvas.draw()
    assert labelled_ticks(ax.yaxis) and not any("$" in t for t in labelled_ticks(ax.yaxis))  # no mathtext
    pyplot().close(fig)


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory):
    """A finished metrics-only sweep of 6 samples x 2 controllers, as run_sweep returns it."""
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "base.yaml").write_text(
        f"name: short\nextends: {REPO / 'scenarios' / 'paper' / 'case_c.yaml'}\n"
        "simulation: {duration: 0.05}\ntrajectory: {duration: 0.05}\n"
    )
    body = f"controllers: [ctc_smc, tde_smc]\nsamples: 6\nseed: 5\ndraws:\n  {MASS}: {{uniform: [10.0, 16.0]}}\n"
    (folder / "tiny.yaml").write_text(f"name: tiny\nscenario: base.yaml\n{body}")
    sweep, _ = load_sweep(folder / "tiny.yaml")
    with ThreadExecutor(2) as executor:
        return run_sweep(sweep, folder / "out", executor, command=["test"])


def test_a_sweep_keeps_no_metrics_per_run_and_its_summary_two_columns(swept) -> None:
    assert len(swept.outcomes) == 12 and {o.status for o in swept.outcomes} == {Status.OK}
    assert all(o.metrics is None for o in swept.outcomes)  # the dataset's rows have them
    place = ["sample", "controller", MASS, "status", "error"]
    assert sorted(swept.summary.columns) == sorted([*place, *SUMMARY_COLUMNS])
    full = swept.frame  # read from the store when asked: every metric
    assert {f"rms_error.{d}" for d in ("base_x", "arm1_j1", "arm2_j3")} <= set(full.columns)
    pd.testing.assert_frame_equal(full[swept.summary.columns], swept.summary)


def test_the_report_reads_the_columns_it_draws_and_no_other(swept) -> None:
    frame = summary_frame(swept.root, columns=sweep_report.REPORTED, prefixes=("rms_error.",))
    full = swept.frame
    dofs = [c for c in full.columns if c.startswith("rms_error.")]
    drawn = [c for c in full.columns if c.startswith("max_") and c.removeprefix("max_") in sweep_report.SWEPT]
    assert len(dofs) == 9 and len(drawn) >= 6  # input_tv_cmd only where the actuators have dynamics
    expected = ["sample", "controller", MASS, "status", "error", "diverged_at", "max_rms_error", *drawn, *dofs]
    assert sorted(frame.columns) == sorted(expected)
    assert len(full.columns) > 2 * len(frame.columns)  # what it leaves unread
    pd.testing.assert_frame_equal(frame, full[frame.columns])


def test_a_drawn_axis_on_a_log_scale_has_two_labelled_ticks_or_more() -> None:
    """A payload drawn in [0, 6] kg spans decades (log x), while its bins' medians span one: 1-2-5 ticks."""
    frame = many_runs(2_000, seed=2)
    frame[MASS] = np.repeat(np.random.default_rng(3).uniform(0.0, 6.0, 2_000), 2)
    fig = sweep_report.axis_panel(frame, MASS, "kg", False, CONTROLLERS, controller_styles(CONTROLLERS))
    (ax,) = axes_of(fig)
    fig.canvas.draw()
    assert ax.get_xscale() == "log"
    assert len(labelled_ticks(ax.xaxis)) >= 2, labelled_ticks(ax.xaxis)
    pyplot().close(fig)
