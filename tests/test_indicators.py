"""The indicators of a sliding-mode study (spacectl.sim.metrics): chattering (total variation per second, the
power above f_c), control energy, peak input, time at saturation, the settled RMS error; each against an
independent computation on a synthetic series and on a stored run of the paper robot, the defaults, and the
``indicators:`` section's located problems."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli
from support.fake_runs import DOC, fake_run, prov
from support.refusals import refused

from spacectl.files.errors import SpacectlFileError
from spacectl.sim.metrics import (
    DEFAULT_CHATTERING_HZ,
    INDICATORS,
    IndicatorSettings,
    indicator_settings,
    metrics,
)
from spacectl.store.runs import StoredRun, iter_runs, read_metrics, read_timeseries, write_run
from spacectl.views.baseline import LATER, Tolerances, make_baseline, read_baseline, write_baseline
from spacectl.views.check import check
from spacectl.views.compare import compare

REPO = Path(__file__).resolve().parents[1]
CASE_A = REPO / "scenarios" / "paper" / "case_a.yaml"

DELTA = 1e-3
T = 2.0  # 2000 periods: whole cycles of every tone below


def run_of(F: np.ndarray, e: np.ndarray | None = None):
    """A synthetic run of one DOF whose input is ``F`` (one sample per t_k = k delta, k = 0 .. T / delta)."""
    base = fake_run(dofs=("arm1_j1",), n=len(F))
    F = np.asarray(F, dtype=float).reshape(-1, 1)
    e = np.zeros_like(F) if e is None else np.asarray(e, dtype=float).reshape(-1, 1)
    return dataclasses.replace(base, period=DELTA, t=np.arange(len(F)) * DELTA, F=F, e=e)


T_K = np.arange(round(T / DELTA) + 1) * DELTA


def test_sine_total_variation_is_four_amplitudes_per_period() -> None:
    """A sine sampled at its peaks (f delta = 1/4 of a cycle per sample times an integer) varies by 4 A a cycle:
    TV / T = 4 A f."""
    A, f = 3.0, 5.0  # 200 samples a cycle, the peaks on samples
    m = metrics(run_of(A * np.sin(2 * np.pi * f * T_K)))
    assert m.input_tv["arm1_j1"] == pytest.approx(4 * A * f, rel=1e-12)
    assert m.peak_input["arm1_j1"] == pytest.approx(A, rel=1e-12)


def test_sine_energy_is_half_the_square_amplitude_times_the_time() -> None:
    A, f = 2.5, 7.0
    m = metrics(run_of(A * np.sin(2 * np.pi * f * T_K + 0.3)))
    assert m.input_energy["arm1_j1"] == pytest.approx(A * A * T / 2, rel=1e-12)


@pytest.mark.parametrize(("f_c", "expected"), [(10.0, 0.25**2 / (1 + 0.25**2)), (2.0, 1.0), (50.0, 0.0)])
def test_power_above_f_c_of_a_two_tone_input(f_c: float, expected: float) -> None:
    """Tones at 3 Hz (amplitude 1) and 40 Hz (0.25), whole cycles in T: above 10 Hz lies 0.25^2 / (1 + 0.25^2)
    of the power, above 2 Hz all of it, above 50 Hz none."""
    F = np.sin(2 * np.pi * 3.0 * T_K) + 0.25 * np.cos(2 * np.pi * 40.0 * T_K)
    m = metrics(run_of(F), IndicatorSettings(chattering_hz=f_c))
    assert m.input_hf_power["arm1_j1"] == pytest.approx(expected, abs=1e-12)
    assert m.chattering_hz == f_c


def test_the_mean_counts_as_power_below_f_c() -> None:
    """A constant 1 plus a 40 Hz tone of amplitude 1: power 1 + 1/2, a third of it above 10 Hz."""
    m = metrics(run_of(1.0 + np.sin(2 * np.pi * 40.0 * T_K)))
    assert m.input_hf_power["arm1_j1"] == pytest.approx(1 / 3, abs=1e-12)


def test_time_at_saturation_counts_the_held_values_at_the_bound() -> None:
    """A sine clipped at F_max = A / 2 is at its bound where |sin| >= 1/2: two thirds of each cycle (the held
    values of [0, T): T / delta of them)."""
    A, f = 1.0, 4.0
    F = np.clip(A * np.sin(2 * np.pi * f * T_K + 0.1), -A / 2, A / 2)
    m = metrics(run_of(F), IndicatorSettings(saturation=[A / 2]))
    by_hand = DELTA * sum(1 for x in F[:-1] if abs(x) >= A / 2)
    assert m.saturated_time["arm1_j1"] == by_hand
    assert by_hand == pytest.approx(2 * T / 3, abs=4 * f * T * DELTA)  # a sample's rounding at each of 4 crossings
    assert metrics(run_of(F)).saturated_time["arm1_j1"] == 0.0  # no actuator bound: never saturated


def test_commanded_input_has_its_own_total_variation() -> None:
    """A law that chatters (+-1 each period) behind an actuator that passes its mean (0): the commanded
    input's TV is 2 per period, the applied input's 0; a run without F_cmd has no input_tv_cmd."""
    applied = run_of(np.zeros_like(T_K))
    command = (-1.0) ** np.arange(len(T_K))
    m = metrics(dataclasses.replace(applied, F_cmd=command.reshape(-1, 1)))  # RunResult.F_cmd: an actuators run
    assert m.input_tv_cmd["arm1_j1"] == pytest.approx(2.0 / DELTA, rel=1e-12)
    assert m.input_tv["arm1_j1"] == 0.0
    assert metrics(applied).input_tv_cmd is None


def test_saturation_is_read_from_the_stored_document(tmp_path: Path) -> None:
    """actuators.f_max of the document stored with the run, one bound for every DOF."""
    run = fake_run(n=120)
    doc = {**DOC, "simulation": {"duration": 0.119}, "actuators": {"f_max": 1.0}}
    m = read_metrics(write_run(tmp_path, "synthetic", "ctl", run, doc, prov()))
    for j, d in enumerate(run.dof_names):
        assert m["saturated_time"][d] == run.period * sum(1 for x in run.F[:-1, j] if abs(x) >= 1.0)
    assert max(m["saturated_time"].values()) > 0.0


def test_settled_rms_error_starts_at_settled_after() -> None:
    e = np.where(T_K < 0.5, 1.0, 0.1 * np.cos(2 * np.pi * 2.0 * T_K))
    m = metrics(run_of(np.zeros_like(T_K), e), IndicatorSettings(settled_after=0.5))
    after = e[T_K >= 0.5]
    assert m.rms_error_settled["arm1_j1"] == pytest.approx(math.sqrt(sum(x * x for x in after) / len(after)))
    assert m.rms_error["arm1_j1"] > 5 * m.rms_error_settled["arm1_j1"]  # the transient is out
    assert m.settled_after == 0.5


def test_defaults() -> None:
    """f_c 10 Hz; the settled window from t_f when the motion ends within the first half of the run, else from
    half the run (the paper's t_f is its whole run)."""
    assert DEFAULT_CHATTERING_HZ == 10.0
    short = {"trajectory": {"duration": 3.0}, "simulation": {"duration": 10.0}}
    assert indicator_settings(short) == IndicatorSettings(10.0, 3.0, None)
    paper = {"trajectory": {"duration": 10.0}, "simulation": {"duration": 10.0}}
    assert indicator_settings(paper).settled_after == 5.0
    set_here = {**paper, "indicators": {"chattering_hz": 25.0, "settled_after": 2.0}, "actuators": {"f_max": 4}}
    assert indicator_settings(set_here) == IndicatorSettings(25.0, 2.0, 4)
    m = metrics(run_of(np.zeros_like(T_K)))  # no settings at all: the second half of the run
    assert (m.chattering_hz, m.settled_after) == (10.0, T / 2)


def test_diverged_run_has_no_indicators() -> None:
    m = metrics(fake_run(diverged_at=0.02))
    assert all(getattr(m, i.name) is None for i in INDICATORS)


def by_hand(F: np.ndarray, e: np.ndarray, t: np.ndarray, f_c: float, settled_after: float) -> dict[str, float]:
    """The indicators of one DOF in plain Python loops (the periodogram by the DFT's definition, O(N^2) for
    the few hundred samples of a short run)."""
    n, delta, duration = len(F) - 1, t[1] - t[0], t[-1] - t[0]
    held = F[:n]
    power = []
    for m in range(n // 2 + 1):
        re = sum(x * math.cos(2 * math.pi * m * k / n) for k, x in enumerate(held))
        im = sum(x * math.sin(2 * math.pi * m * k / n) for k, x in enumerate(held))
        weight = 1.0 if m == 0 or 2 * m == n else 2.0
        power.append((m / (n * delta), weight * (re * re + im * im)))
    settled = [x for x, tk in zip(e, t, strict=True) if tk >= settled_after]
    return {
        "input_tv": sum(abs(F[k + 1] - F[k]) for k in range(len(F) - 1)) / duration,
        "input_energy": sum(x * x * delta for x in held),
        "peak_input": max(abs(x) for x in F),
        "input_hf_power": sum(p for f, p in power if f > f_c) / sum(p for _, p in power),
        "rms_error_settled": math.sqrt(sum(x * x for x in settled) / len(settled)),
    }


def assert_stored_indicators(run_dir: Path, dofs: list[str]) -> None:
    m, series = read_metrics(run_dir), read_timeseries(run_dir)
    t = series["t"].to_numpy()
    for d in dofs:
        want = by_hand(
            series[f"F.{d}"].to_numpy(), series[f"e.{d}"].to_numpy(), t, m["chattering_hz"], m["settled_after"]
        )
        for name, value in want.items():
            assert m[name][d] == pytest.approx(value, rel=1e-9, abs=1e-300), (name, d)
        assert m["saturated_time"][d] == 0.0  # no actuators section


def test_stored_synthetic_run_matches_its_series(tmp_path: Path) -> None:
    """The settings from the document stored with the run (write_run without the caller's metrics)."""
    doc = {**DOC, "simulation": {"duration": 0.119}, "indicators": {"chattering_hz": 100.0, "settled_after": 0.05}}
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(n=120), doc, prov())
    m = json.loads((path / "metrics.json").read_text())
    assert (m["chattering_hz"], m["settled_after"]) == (100.0, 0.05)
    assert 0.0 < min(m["input_hf_power"].values()) < 1.0  # white noise: part of its power on each side
    assert_stored_indicators(path, list(m["rms_error"]))


@pytest.mark.slow
def test_stored_paper_run_matches_its_series(cli: Cli, tmp_path: Path) -> None:
    """Case A's TDE-SMC over 0.3 s of the paper robot, stored by spacectl run with f_c 50 Hz and the settled
    window from 0.1 s: every indicator of metrics.json equals its recomputation from timeseries.parquet."""
    sets = ["--set", "simulation.duration=0.3", "--set", "indicators.chattering_hz=50"]
    sets += ["--set", "indicators.settled_after=0.1"]
    result = cli("run", CASE_A, "-c", "tde_smc", "--out", tmp_path, "--quiet", *sets)
    assert result.exit_code == 0, result.output
    run_dir = tmp_path / "case_a" / "tde_smc"
    m = read_metrics(run_dir)
    assert (m["chattering_hz"], m["settled_after"]) == (50.0, 0.1)
    assert len(m["input_tv"]) == 9 and "input_tv_cmd" not in m  # no actuators: no commanded input apart
    assert_stored_indicators(run_dir, list(m["rms_error"]))
    listed = cli("compare", run_dir, "--metric", "input_hf_power", "--format", "json")
    assert listed.exit_code == 0, listed.output
    assert json.loads(listed.stdout)["runs"][0]["values"] == m["input_hf_power"]


@pytest.mark.parametrize(
    ("section", "column", "message"),
    [
        ("chattering_hz: -5", 18, "indicators.chattering_hz: must be greater than 0 (got -5)"),
        ("settled_after: 12.0", 18, "indicators.settled_after: 12 s is not before the end of the simulation (10 s)"),
        ("chattering_hz: 600", 18, "indicators.chattering_hz: 600 Hz is not below the Nyquist rate of controller"),
        ("settled_after: -1", 18, "indicators.settled_after: must be at least 0 (got -1)"),
    ],
)
def test_indicators_section_problems_are_located(
    cli: Cli, tmp_path: Path, section: str, column: int, message: str
) -> None:
    path = tmp_path / "ind.yaml"
    path.write_text(f"extends: {CASE_A}\nname: ind\nindicators:\n  {section}\n")
    problem = refused(cli("validate", path), path)
    assert problem.text.startswith(f"{path}:4:{column}: {message}"), problem


def _stored_runs(root: Path) -> list:
    """Two ok runs and a diverged one, stored with every indicator."""
    write_run(root, "synthetic", "a", fake_run(n=120), DOC, prov())
    write_run(root, "synthetic", "b", dataclasses.replace(fake_run(n=120), controller="b"), DOC, prov())
    write_run(root, "synthetic", "c", fake_run(n=12, diverged_at=0.011), DOC, prov())
    return list(iter_runs(root))


def test_a_baseline_holds_the_indicators_and_check_compares_them(tmp_path: Path) -> None:
    """Runs that have every indicator make a baseline with its later section, read back value for value; a
    moved input_tv fails the check; a baseline without the section (as committed before it) checks Eq. 43's
    values alone, so the new indicators cannot fail it."""
    runs = _stored_runs(tmp_path / "store")
    document = make_baseline(runs, Tolerances(), "test")
    assert document["later"]["columns"] == list(LATER) and list(document)[-1] == "later"
    path = tmp_path / "b.json"
    write_baseline(path, document)
    baseline = read_baseline(path)
    stored = {f"{r.scenario}/{r.controller}": r.metrics for r in runs}
    for label, run in baseline.runs.items():
        for name in LATER:
            assert (run.metrics or {}).get(name) == stored[label][name], (label, name)
    assert check(baseline, runs).passed
    moved = copy.deepcopy(runs[0].metrics)
    moved["input_tv"]["arm1_j1"] *= 1.001
    result = check(baseline, [StoredRun(runs[0].path, moved, runs[0].provenance), *runs[1:]])
    assert [(d.metric, d.dof) for d in result.drifts] == [("input_tv", "arm1_j1")]
    old = {k: v for k, v in document.items() if k != "later"}
    old["size"] = {**old["size"], "values": document["size"]["values"] - 2 * len(LATER) * len(fake_run().dof_names)}
    write_baseline(path, old)
    assert check(read_baseline(path), [StoredRun(runs[0].path, moved, runs[0].provenance), *runs[1:]]).passed


def test_a_later_section_that_disagrees_with_its_runs_is_located(tmp_path: Path) -> None:
    document = make_baseline(_stored_runs(tmp_path / "store"), Tolerances(), "test")
    document["later"]["runs"][0][3] = document["later"]["runs"][0][3][:2]  # input_tv of 2 DOFs for 5
    path = tmp_path / "b.json"
    write_baseline(path, document)
    with pytest.raises(SpacectlFileError) as info:
        read_baseline(path)
    problems = str(info.value).splitlines()
    assert any(": later.runs.0.3: run synthetic/a: input_tv needs 5 values (got 2)" in p for p in problems), problems


@pytest.mark.slow
def test_a_sweep_summary_carries_the_indicators_and_its_report_plots_them(cli: Cli, tmp_path: Path) -> None:
    """Case C for 0.3 s at two periods of the TDE-SMC: the sweep's dataset has every indicator per DOF and its
    max over the DOFs, equal to the runs' metrics.json (kept with --keep); the report draws each against the
    swept period."""
    from spacectl.store.sweep_table import column_units, read_table

    (tmp_path / "short.yaml").write_text(
        f"extends: {REPO / 'scenarios' / 'paper' / 'case_c.yaml'}\nname: case_c_short\nsimulation: {{duration: 0.3}}\n"
    )
    (tmp_path / "sweep.yaml").write_text(
        "name: delta\nscenario: short.yaml\ncontrollers: [tde_smc]\n"
        "grid:\n  controllers.tde_smc.period: [0.001, 0.002]\n"
    )
    ran = cli("sweep", tmp_path / "sweep.yaml", "-o", tmp_path / "out", "--workers", "1", "--keep", "tde_smc")
    assert ran.exit_code == 0, ran.output
    root = tmp_path / "out" / "delta"
    frame = read_table(root).to_pandas()
    assert len(frame) == 2
    units = column_units(root)
    assert units["rms_error.base_x"] == "m" and units["rms_error.arm1_j1"] == "rad"
    assert units["input_energy.arm1_j1"] == "N^2 m^2 s" and units["max_rms_error"] == "m or rad"
    for row in frame.to_dict("records"):
        m = read_metrics(root / row["sample"] / row["controller"])
        for name in ("rms_error_settled", "peak_input", "input_energy", "input_tv", "input_hf_power", "saturated_time"):
            assert row[f"max_{name}"] == max(m[name].values())
            assert all(row[f"{name}.{d}"] == v for d, v in m[name].items())
    report = cli("report", root, "-o", tmp_path / "sweep.md")
    assert report.exit_code == 0, report.output
    figures = {p.name for p in (tmp_path / "sweep_figures").iterdir()}
    assert {"input_tv_vs_0.svg", "input_hf_power_vs_0.svg", "saturated_time_vs_0.svg"} <= figures


def test_a_run_stored_before_the_indicators_reads_as_not_stored(tmp_path: Path) -> None:
    """metrics.json without the later indicators (a store made before them) is still a sound run: compare
    says its values are not stored, rather than calling it diverged."""
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    doc = json.loads((path / "metrics.json").read_text())
    old = {k: v for k, v in doc.items() if k not in (*LATER, "chattering_hz", "settled_after")}
    (path / "metrics.json").write_text(json.dumps(old, indent=2) + "\n")
    [run] = list(iter_runs(tmp_path))
    assert run.metrics == old
    [row] = compare([run], "input_tv").rows
    assert row.values is None and row.status_text() == "not stored"
    assert compare([run], "rms_error").rows[0].status_text() == "ok"
