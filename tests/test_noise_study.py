"""The noise study (issue 19, item 6): scenarios/studies/case_c_sensors.yaml and its sweep case_c_noise.yaml,
``sensors.noise_scale``, and the report's section of where each controller breaks down
(spacectl.views.report.noise), its headline checked against an independent computation on synthetic rows, a
short variant run end to end, and the docs' reading of the committed report."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from support.cli import Cli
from support.refusals import refused

from spacectl.run.expand import load_sweep
from spacectl.scenario.load import load_scenario
from spacectl.sim.result import Status
from spacectl.store import sweep_table
from spacectl.views.report.figures import Figure, law_styles
from spacectl.views.report.noise import NOISE_AXIS, breakdowns, noise_blocks
from spacectl.views.report.tables import Table

REPO = Path(__file__).resolve().parents[1]
STUDIES = REPO / "scenarios" / "studies"
SENSORS = STUDIES / "case_c_sensors.yaml"
SWEEP = STUDIES / "case_c_noise.yaml"
REPORT = REPO / "reports" / "case_c_noise.md"
DOFS = ("base_x", "base_yaw", "arm1_j1")
LEVELS = (0.0, 0.1, 0.3, 1.0, 3.0, 10.0)


def _frame(curves: dict[str, dict[float, list[float] | str]]) -> pd.DataFrame:
    """A sweep summary of the columns the section reads: per controller, per level, the RMS error of each DOF
    (or a status), shuffled so that nothing relies on the rows' order."""
    rows = []
    for controller, by_level in curves.items():
        for level, value in by_level.items():
            row = {"sample": f"s{LEVELS.index(level):04d}", "controller": controller, NOISE_AXIS: level}
            if isinstance(value, str):
                row.update({"status": value, "max_rms_error": None, "max_input_tv": None, "max_input_hf_power": None})
            else:
                row.update({"status": Status.OK.value, "max_rms_error": max(value)})
                row.update({f"rms_error.{d}": v for d, v in zip(DOFS, value, strict=True)})
                row.update({"max_input_tv": 100.0 * (1.0 + level), "max_input_hf_power": 0.5 + level / 100.0})
            rows.append(row)
    frame = pd.DataFrame(rows).sample(frac=1.0, random_state=3).reset_index(drop=True)
    frame.attrs["axes"] = [NOISE_AXIS]
    return frame


def _independent(levels: list[float], rms: np.ndarray) -> tuple[float, str]:
    """The doubling level by another route: the ratio of every DOF to its own noise-free value, the first
    level whose largest ratio is >= 2, numpy's interpolation on the two levels around it."""
    ratio = rms / rms[0]
    worst = ratio.max(axis=1)
    j = int(np.flatnonzero(worst >= 2.0)[0])
    return float(np.interp(2.0, worst[j - 1 : j + 1], levels[j - 1 : j + 1])), DOFS[int(ratio[j].argmax())]


def test_the_headline_is_an_independent_computation_on_synthetic_rows() -> None:
    a = np.array([1e-5, 3e-6, 2e-4])  # noise-free RMS errors per DOF, m and rad
    linear = {s: list(a * (1.0 + np.array([0.7, 2.5, 1.1]) * s)) for s in LEVELS}  # base_yaw's ratio leads
    quadrature = {s: list(a * np.sqrt(1.0 + (np.array([0.2, 0.9, 3.0]) * s) ** 2)) for s in LEVELS}
    late = {s: list(a * (1.0 + 0.01 * s)) for s in LEVELS}  # at most 1.1: never doubles
    diverging = {**late, 3.0: Status.DIVERGED.value, 10.0: Status.DIVERGED.value}
    gapped = {**linear, 0.3: Status.ERROR.value}  # a failed run is left out: the bracket is 0.1 .. 1
    frame = _frame({
        "linear": linear, "quadrature": quadrature, "late": late, "diverging": diverging, "gapped": gapped,
        "unstable": {**linear, 0.0: Status.DIVERGED.value},
    })  # fmt: skip
    found = {b.controller: b for b in breakdowns(frame, list(dict.fromkeys(frame["controller"])))}

    # linear in the noise level, one DOF leading throughout: exactly where 1 + 2.5 s = 2
    assert found["linear"].level == pytest.approx(1.0 / 2.5, rel=1e-12)
    assert found["linear"].dof == "base_yaw"
    level, dof = _independent(list(LEVELS), np.array(list(quadrature.values())))
    assert (found["quadrature"].level, found["quadrature"].dof) == (pytest.approx(level, rel=1e-12), dof)
    assert dof == "arm1_j1" and 0.3 < level < 1.0  # the test's own curve doubles between these levels
    assert found["late"].level is None and found["late"].text == "not reached in the swept range (up to 10)"
    assert found["late"].diverged_from is None
    assert found["diverging"].text == "between 1 and 3 (diverged at 3)" and found["diverging"].diverged_from == 3.0
    ratios_kept = np.array([linear[s] for s in (0.0, 0.1, 1.0)])
    assert found["gapped"].level == pytest.approx(_independent([0.0, 0.1, 1.0], ratios_kept)[0], rel=1e-12)
    assert found["unstable"].level is None and "no noise-free run" in found["unstable"].text


def test_the_section_tabulates_the_headline_and_the_chattering_at_0_and_1() -> None:
    a = [1e-5, 3e-6, 2e-4]
    frame = _frame({"tde": {s: [x * (1.0 + s) for x in a] for s in LEVELS}, "smc": {s: a for s in LEVELS}})
    man = {"grid": {NOISE_AXIS: list(LEVELS)}, "controllers": ["tde", "smc"]}
    document = {"controllers": {"tde": {"type": "tde_smc", "period": 0.002}, "smc": {"type": "ctc_smc"}}}
    styles = {"tde": _style(), "smc": _style()}
    tables = [b for b in noise_blocks(frame, man, document, styles) if isinstance(b, Table)]
    where, chattering = tables
    assert [r.labels for r in where.rows] == [["smc", "ctc_smc", ""], ["tde", "tde_smc", "2"]]  # by type
    assert where.rows[1].cells[0].text == "1.00e+00 (base_x)"  # 1 + s = 2 at s = 1, every DOF alike
    assert where.rows[1].cells[4].text == "2.00e+00"  # the ratio at level 1
    assert where.rows[0].cells[0].text.startswith("not reached")
    by_level = frame[frame["controller"] == "tde"].set_index(NOISE_AXIS)
    expected = [by_level.loc[s, c] for c in ("max_input_tv", "max_input_hf_power") for s in (0.0, 1.0)]
    assert chattering.rows[1].labels[0] == "tde"
    assert [float(c.text) for c in chattering.rows[1].cells] == pytest.approx(expected, rel=5e-3)
    # not a sweep of the noise level from 0: no section
    assert noise_blocks(frame, {**man, "grid": {NOISE_AXIS: [0.1, 1.0]}}, document, styles) == []
    other = frame.copy()
    other.attrs["axes"] = ["plant.links.arm1.3.mass"]
    assert noise_blocks(other, {**man, "grid": {"plant.links.arm1.3.mass": [12.0]}}, document, styles) == []


MASS = "plant.links.arm1.3.mass"


def test_with_another_axis_each_of_its_values_is_a_group_compared_with_its_own_noise_free_run() -> None:
    """The noise level beside a swept mass (its draws or grid values): per mass value, each controller's ratio
    against its own noise-free run at that mass, a row per controller and value, a panel per value."""
    a = np.array([1e-5, 3e-6, 2e-4])
    slope = {("tde", 10.0): 1.0, ("tde", 16.0): 4.0, ("smc", 10.0): 0.25, ("smc", 16.0): 2.0}  # r = 1 + k s
    parts = []
    for mass in (16.0, 10.0):  # the runs' order: the groups' order
        by = {c: {s: list(a * (3.0 if mass == 16.0 else 1.0) * (1.0 + slope[c, mass] * s)) for s in LEVELS}
              for c in ("tde", "smc")}  # fmt: skip
        part = _frame(by)
        part[MASS] = mass
        parts.append(part)
    frame = pd.concat(parts, ignore_index=True).sample(frac=1.0, random_state=5).reset_index(drop=True)
    frame.attrs["axes"] = [MASS, NOISE_AXIS]
    frame = frame.sort_values([MASS], ascending=False, kind="stable")  # the groups in the order of the runs
    man = {"grid": {MASS: [16.0, 10.0], NOISE_AXIS: list(LEVELS)}, "controllers": ["tde", "smc"]}
    document = {"controllers": {"tde": {"type": "tde_smc", "period": 0.002}, "smc": {"type": "ctc_smc"}}}
    styles = law_styles(["tde", "smc"], document)
    blocks = noise_blocks(frame, man, document, styles)
    where, chattering = [b for b in blocks if isinstance(b, Table)]
    assert where.label_headers[-1] == MASS and chattering.label_headers == where.label_headers
    assert [r.labels for r in where.rows] == [
        ["smc", "ctc_smc", "", "16"], ["tde", "tde_smc", "2", "16"], ["smc", "ctc_smc", "", "10"],
        ["tde", "tde_smc", "2", "10"],
    ]  # fmt: skip
    for row in where.rows:  # 1 + k s = 2 at s = 1 / k, every DOF alike (base_x, the first, is named)
        k = slope[row.labels[0], float(row.labels[3])]
        level, _ = _independent(list(LEVELS), np.array([a * (1.0 + k * s) for s in LEVELS]))
        if 1.0 / k <= LEVELS[-1]:
            assert float(row.cells[0].text.split()[0]) == pytest.approx(level, rel=5e-3), row
        assert row.cells[4].text == f"{1.0 + k:.2e}"  # the ratio at level 1, against the group's own level 0
    tv = {(r.labels[0], r.labels[3]): r.cells[0].text for r in chattering.rows}
    assert len(tv) == 4
    (figure,) = [b for b in blocks if isinstance(b, Figure)]
    assert [p.name for p in figure.panels] == ["noise_ratio_g0", "noise_ratio_g1"]
    assert f"{MASS} = 16" in figure.panels[0].title and f"{MASS} = 10" in figure.panels[1].title
    for panel in figure.panels:  # each controller in its own colour and marker, in every panel
        for style in styles.values():
            assert style.color in panel.svg
    # the noise level alone: a row per controller, as before
    alone = frame[frame[MASS] == 10.0].drop(columns=[MASS])
    alone.attrs["axes"] = [NOISE_AXIS]
    single = [b for b in noise_blocks(alone, {**man, "grid": {NOISE_AXIS: list(LEVELS)}}, document, styles)]
    assert [r.labels for r in single[1].rows] == [["smc", "ctc_smc", ""], ["tde", "tde_smc", "2"]]
    assert [p.name for p in single[-1].panels] == ["noise_ratio"]


def test_every_law_and_period_has_its_own_colour_and_marker() -> None:
    """The study's eight controllers: a hue per law, its periods in shades (the shortest darkest), a marker
    each; a controller the document does not type is a law of its own."""
    periods = {"ctc": [0.00025, 0.000125], "ctc_smc": [0.001, 0.0005, 0.002], "tde_smc": [0.001, 0.0005, 0.002]}
    specs = {f"{law}_{p * 1e3:g}ms": {"type": law, "period": p} for law, ps in periods.items() for p in ps}
    styles = law_styles([*specs, "mine"], {"controllers": specs})
    assert len({s.color for s in styles.values()}) == len({s.marker for s in styles.values()}) == len(specs) + 1
    for law, ps in periods.items():
        shades = [styles[f"{law}_{p * 1e3:g}ms"].color for p in sorted(ps)]
        lightness = [sum(int(c[i : i + 2], 16) for i in (1, 3, 5)) for c in shades]
        assert lightness == sorted(lightness), (law, shades)  # darkest first: the shortest period
    assert law_styles(["a", "b"], {}) == law_styles(["b", "a"], {"controllers": {}})


def _style():
    from spacectl.views.report.figures import Style

    return Style("#1f77b4")


def test_the_study_files_validate() -> None:
    sweep, _source = load_sweep(SWEEP)
    values = [s.values[NOISE_AXIS] for s in sweep.samples]
    assert values[0] == 0.0 and 1.0 in values and values == sorted(values)
    assert set(sweep.controllers) == {
        "ctc", "ctc_0.125ms", "ctc_smc", "ctc_smc_0.5ms", "ctc_smc_2ms", "tde_smc", "tde_smc_0.5ms", "tde_smc_2ms",
    }  # fmt: skip
    scenario = load_scenario(SENSORS)
    periods = {name: c.period for name, c in scenario.controllers.items()}
    assert periods["tde_smc_2ms"] == 0.002 and periods["ctc_0.125ms"] == 0.000125 and periods["ctc"] == 0.00025
    sensors = scenario.sensors
    assert sensors is not None and sensors.difference and sensors.filter_hz == 100.0
    assert sensors.quantum[3:].tolist() == [2.0 * math.pi / 131072] * 6  # 17 bits on every joint


def test_noise_scale_scales_every_noise_std_and_leaves_the_rest() -> None:
    stated = load_scenario(SENSORS).sensors
    for k in (0.0, 3.0):
        scaled = load_scenario(SENSORS, overrides={NOISE_AXIS: k}).sensors
        assert scaled is not None and stated is not None
        np.testing.assert_array_equal(scaled.q_std, k * stated.q_std)
        np.testing.assert_array_equal(scaled.quantum, stated.quantum)
        assert (scaled.difference, scaled.filter_hz, scaled.bandwidth_hz) == (True, 100.0, 10.0)
    assert not load_scenario(SENSORS, overrides={NOISE_AXIS: 0.0}).sensors.q_std.any()


@pytest.mark.parametrize(
    ("text", "located"),
    [
        ("sensors:\n  noise_scale: -1.0\n", "4:16: sensors.noise_scale: must be at least 0"),
        ("sensors:\n  noise_scale: .inf\n", "4:16: sensors.noise_scale"),
        (
            "sensors:\n  q_noise: 10.0\n  noise_scale: 1.0e308\n",
            "5:16: sensors.noise_scale: 1e+308 times a noise std is not a finite number",
        ),
    ],
)
def test_a_bad_noise_scale_is_one_located_line(cli: Cli, tmp_path: Path, text: str, located: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(f"extends: {REPO / 'scenarios' / 'paper' / 'case_c.yaml'}\nname: bad\n{text}")
    problem = refused(cli("validate", path), path)
    assert problem.text.startswith(f"{path}:{located}"), problem


def _headline(text: str, title: str = "Where each controller breaks down") -> dict[str, list[str]]:
    """The rows of one of the report's tables (by its title), by controller."""
    lines = text.split(f"### {title}", 1)[1].splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("| "))
    table = lines[first : next(i for i in range(first, len(lines)) if not lines[i].startswith(("| ", "|-")))]
    rows = [[c.strip() for c in line.strip("| ").split(" | ")] for line in table if line.startswith("| ")]
    return {r[0]: r[1:] for r in rows[1:]}


def _level(cell: str) -> float:
    match = re.match(r"([0-9.e+-]+) \(", cell)
    assert match, cell
    return float(match.group(1))


def test_the_docs_reading_of_the_committed_report_holds() -> None:
    """docs/hardware-study.md says, in words, what the committed report computes: this holds it to them."""
    text = REPORT.read_text()
    rows = _headline(text)
    doubles = {c: _level(r[2]) for c, r in rows.items()}
    diverges = {c: float(r[3]) for c, r in rows.items()}
    # at the sensors as stated, the base's position noise sets the error: base_y doubles first, r(1) > 10
    assert all(r[2].endswith("(base_y)") for r in rows.values()), rows
    assert min(float(r[6]) for r in rows.values()) > 10.0
    # the CTC's noise-free error is the smallest, so the least noise doubles it
    free = {c: float(r[4]) for c, r in rows.items()}
    assert max(free["ctc"], free["ctc_0.125ms"]) < min(v for c, v in free.items() if "smc" in c)
    assert max(doubles["ctc"], doubles["ctc_0.125ms"]) < min(v for c, v in doubles.items() if "smc" in c)
    # the TDE-SMC's doubling level grows with its period (its estimate divides the noise's increments by delta)
    assert doubles["tde_smc_0.5ms"] < doubles["tde_smc"] < doubles["tde_smc_2ms"]
    # the CTC-SMC, whose model error dominates its noise-free run, doubles last
    assert min(doubles["ctc_smc"], doubles["ctc_smc_0.5ms"], doubles["ctc_smc_2ms"]) > doubles["tde_smc_2ms"]
    # and diverges first; the TDE-SMC diverges last
    smc = {diverges[c] for c in ("ctc_smc", "ctc_smc_0.5ms", "ctc_smc_2ms")}
    tde = {diverges[c] for c in ("tde_smc", "tde_smc_0.5ms", "tde_smc_2ms")}
    assert max(smc) < min(diverges["ctc"], diverges["ctc_0.125ms"]) <= max(diverges["ctc"], diverges["ctc_0.125ms"])
    assert max(diverges["ctc"], diverges["ctc_0.125ms"]) < min(tde)
    # the input chatters without noise: nearly all its power above f_c, the CTC's varying most
    chattering = _headline(text, "Chattering at the paper's settings")
    assert min(float(r[4]) for r in chattering.values()) > 0.95
    tv = {c: float(r[2]) for c, r in chattering.items()}
    assert min(tv["ctc"], tv["ctc_0.125ms"]) > max(v for c, v in tv.items() if "smc" in c)


@pytest.mark.slow
def test_a_short_variant_runs_end_to_end(cli: Cli, tmp_path: Path) -> None:
    """The study at 1 s of simulation, two controllers, three levels: swept, reported, the headline as
    computed from the store's summary (the last level diverges both)."""
    copy = tmp_path / "scenarios"
    shutil.copytree(REPO / "scenarios", copy)
    (copy / "studies" / "short.yaml").write_text(
        "name: short\nextends: case_c_sensors.yaml\nsimulation: {duration: 1.0}\ntrajectory: {duration: 0.4}\n"
    )
    (copy / "studies" / "short_noise.yaml").write_text(
        "name: short_noise\nscenario: short.yaml\ncontrollers: [tde_smc, ctc_smc]\n"
        "grid:\n  sensors.noise_scale: [0.0, 1.0, 1000.0]\n"
    )
    swept = cli.process("sweep", copy / "studies" / "short_noise.yaml", "-o", tmp_path / "sweeps", "-w", "2", "-q")
    assert swept.exit_code == 1, swept.output  # runs diverged, by design
    store = tmp_path / "sweeps" / "short_noise"
    out = tmp_path / "short_noise.md"
    reported = cli.process("report", store, "-o", out)
    assert reported.exit_code == 0, reported.output
    summary = sweep_table.frame(store)  # the sweep's rows (results/)
    rows = _headline(out.read_text())
    assert set(rows) == {"tde_smc", "ctc_smc"}
    for controller, row in rows.items():
        runs = summary[summary["controller"] == controller].set_index(NOISE_AXIS)
        assert runs.loc[1000.0, "status"] == Status.DIVERGED and row[3] == "1000"
        rms = runs.loc[[0.0, 1.0], [c for c in summary.columns if c.startswith("rms_error.")]].to_numpy(float)
        ratio = (rms[1] / rms[0]).max()
        if ratio >= 2.0:
            assert _level(row[2]) == pytest.approx(float(np.interp(2.0, [1.0, ratio], [0.0, 1.0])), rel=5e-3)
        else:
            assert row[2] == "between 1 and 1000 (diverged at 1000)"
    assert (tmp_path / "short_noise_figures" / "noise_ratio.svg").exists()


@pytest.mark.slow
def test_the_ctc_at_half_a_millisecond_diverges_without_noise(cli: Cli, tmp_path: Path) -> None:
    """case_c_sensors.yaml runs the CTC at 0.25 ms and faster only: at 0.5 ms it diverges on the quantised,
    differenced readings alone, as its header says."""
    done = cli.process(
        "run", SENSORS, "-c", "ctc", "--set", f"{NOISE_AXIS}=0", "--set", "controllers.ctc.period=0.0005",
        "-o", tmp_path, "-q",
    )  # fmt: skip
    assert done.exit_code == 1, done.output
    metrics = json.loads((tmp_path / "case_c_sensors" / "ctc" / "metrics.json").read_text())
    assert metrics["status"] == Status.DIVERGED
