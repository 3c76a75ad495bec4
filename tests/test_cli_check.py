"""`spacectl baseline` / `spacectl check` on real (short) runs, and a run folder that reruns anywhere."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from support.cli import Cli
from support.refusals import refused

from spacectl.scenario.load import dump_yaml, resolved_document
from spacectl.views.baseline import COLUMNS, LATER, METRICS, baseline_from_document

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"
ROBOT = REPO / "scenarios" / "robots" / "paper_dual_arm.yaml"
SHORT = 0.05  # s: every code path of a run in a fraction of a second; the 1 ms CTC diverges at 0.033 s


def _short(name: str, folder: Path, controllers: tuple[str, ...]) -> Path:
    """A paper scenario, resolved, cut to SHORT seconds and to some of its controllers."""
    doc = resolved_document(PAPER / f"{name}.yaml")
    doc["simulation"]["duration"] = SHORT
    doc["controllers"] = {c: doc["controllers"][c] for c in controllers}
    path = folder / f"{name}.yaml"
    path.write_text(dump_yaml(doc), encoding="utf-8")
    return path


def _run(cli: Cli, *args: str | Path, code: int = 0) -> None:
    result = cli("run", "--quiet", *args)
    assert result.exit_code == code, result.output


def _json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def store(cli: Cli, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """case_b/ctc and case_b/tde_smc (ok) and case_a_ctc_1ms/ctc (diverged), SHORT seconds each."""
    folder = tmp_path_factory.mktemp("short")
    _run(cli, _short("case_b", folder, ("ctc", "tde_smc")), "--out", folder / "runs")
    _run(cli, _short("case_a_ctc_1ms", folder, ("ctc",)), "--out", folder / "runs", code=1)
    return folder / "runs"


@pytest.fixture(scope="module")
def baseline(cli: Cli, store: Path) -> Path:
    out = store.parent / "baseline.json"
    result = cli("baseline", store, "-o", out)
    assert result.exit_code == 0, result.output
    assert result.stdout == f"wrote {out} (3 runs, 2 scenarios)\n"
    return out


def _row(doc: dict, label: str) -> list:
    """The row of run ``label`` in a baseline document (format 2: one list per run, COLUMNS)."""
    return next(row for row in doc["runs"] if row[0] == label)


def _set(doc: dict, label: str, metric: str, dof: str, factor: float) -> None:
    """Scale one stored value of a baseline document."""
    row = _row(doc, label)
    layout = doc["layouts"][row[COLUMNS.index("layout")]]
    keys = layout["momentum_drift" if metric == "momentum_drift" else "dofs"]
    row[COLUMNS.index(metric)][keys.index(dof)] *= factor


def _edited(baseline: Path, tmp_path: Path, edit) -> Path:
    doc = _json(baseline)
    edit(doc)
    out = tmp_path / "edited.json"
    out.write_text(json.dumps(doc, indent=2), encoding="utf-8")
    return out


@pytest.mark.slow
def test_the_baseline_holds_every_indicator_status_and_provenance(store: Path, baseline: Path) -> None:
    doc = _json(baseline)
    assert list(doc)[:2] == ["format", "size"] and doc["format"] == 2
    values = 2 * (4 * 9 + 2 + len(LATER) * 9)  # the later indicators too (its later section)
    assert doc["size"] == {"runs": 3, "values": values, "scenarios": 2, "fields": doc["size"]["fields"]}
    runs = baseline_from_document(doc).runs
    assert list(runs) == ["case_a_ctc_1ms/ctc", "case_b/ctc", "case_b/tde_smc"]
    tde = runs["case_b/tde_smc"]
    stored = _json(store / "case_b" / "tde_smc" / "metrics.json")
    assert tde.metrics == {k: stored[k] for k in tde.metrics}
    assert set(tde.metrics) == set(METRICS)
    prov = _json(store / "case_b" / "tde_smc" / "provenance.json")
    assert tde.provenance.scenario_sha256 == prov["scenario_sha256"]
    assert tde.provenance.git_commit == prov["git_commit"]
    diverged = runs["case_a_ctc_1ms/ctc"]
    assert (diverged.status, diverged.diverged_at, diverged.samples, diverged.metrics) == (
        "diverged",
        pytest.approx(0.033),
        33,
        None,
    )
    assert doc["why"] and doc["tolerances"]["rtol"] == 1e-6 and doc["tolerances"]["atol"] == 1e-12
    # each scenario once: the base document, and each as the fields where it differs from the base
    [one, two] = doc["scenarios"]["variants"]
    assert (one["set"], one["unset"]) == ([], [])
    assert any(path[:2] == ["controllers", "ctc"] for path, _ in two["set"])


@pytest.mark.slow
def test_unchanged_runs_pass_with_one_line(cli: Cli, store: Path, baseline: Path) -> None:
    result = cli("check", store, "--baseline", baseline)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("ok: 3 runs, ") and result.stdout.count("\n") == 1


@pytest.mark.slow
def test_a_drift_fails_with_the_table_and_the_cause(cli: Cli, store: Path, baseline: Path, tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        _set(doc, "case_b/tde_smc", "rms_input", "arm2_j2", 1.01)
        variant = doc["scenarios"]["variants"][_row(doc, "case_b/tde_smc")[6]]
        variant["sha256"] = "0" * 64  # the baseline's scenario had another lambda
        variant["set"].append([["controllers", "tde_smc", "lambda"], 4.0])
        doc["size"]["fields"] += 1

    result = cli("check", store, "--baseline", _edited(baseline, tmp_path, edit))
    assert result.exit_code == 1, result.output
    lines = result.stdout.splitlines()
    assert lines[0] == "case_b/tde_smc: scenario changed: controllers.tde_smc.lambda 4.0 -> 5.0; 1 value moved"
    assert lines[-1].startswith("FAIL: 1 of 3 runs differ from ")
    [row] = [line for line in lines if "case_b/tde_smc" in line and "rms_input" in line]
    assert "arm2_j2" in row and "-9.90e-03" in row and "9.9e+03" in row  # |change| over the tolerance
    assert max(len(line) for line in lines if str(tmp_path) not in line) <= 100
    loose = cli("check", store, "--baseline", _edited(baseline, tmp_path, edit), "--rtol", "0.02")
    assert loose.exit_code == 0, loose.output


@pytest.mark.slow
def test_junit_parses_with_one_failing_case_per_drifted_run(
    cli: Cli, store: Path, baseline: Path, tmp_path: Path
) -> None:
    def edit(doc: dict) -> None:
        for dof in ("base_x", "arm1_j1"):
            _set(doc, "case_b/ctc", "peak_error", dof, 2.0)
        _row(doc, "case_a_ctc_1ms/ctc")[2] = 0.5

    result = cli("check", store, "--baseline", _edited(baseline, tmp_path, edit), "--format", "junit")
    assert result.exit_code == 1
    root = ET.fromstring(result.stdout)
    cases = {c.get("name"): c.find("failure") for c in root.iter("testcase")}
    assert list(cases) == ["case_a_ctc_1ms/ctc", "case_b/ctc", "case_b/tde_smc"]
    assert [name for name, failure in cases.items() if failure is not None] == ["case_a_ctc_1ms/ctc", "case_b/ctc"]
    assert "peak_error.base_x" in cases["case_b/ctc"].get("message")
    assert "diverged_at" in cases["case_a_ctc_1ms/ctc"].get("message")


@pytest.mark.slow
def test_status_change_missing_and_extra_runs_fail(cli: Cli, store: Path, baseline: Path, tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        row = _row(doc, "case_b/ctc")
        row[1:5] = ["diverged", 0.01, 11, None]
        row[7:] = [None] * 5
        doc["later"]["runs"][doc["runs"].index(row)] = None
        doc["size"]["values"] -= 4 * 9 + 2 + len(LATER) * 9

    result = cli("check", store, "--baseline", _edited(baseline, tmp_path, edit), "--format", "json")
    assert result.exit_code == 1
    [failed] = [r for r in json.loads(result.stdout)["runs"] if not r["passed"]]
    assert failed["run"] == "case_b/ctc"
    assert failed["drifts"][0]["baseline"] == "diverged at t=0.01 s" and failed["drifts"][0]["now"] == "ok"
    missing = cli("check", store / "case_b", "--baseline", baseline, "--format", "markdown")
    assert missing.exit_code == 1
    assert "\n- case_a_ctc_1ms/ctc: missing: in the baseline, not among the runs given\n" in missing.stdout
    shutil.copytree(store, tmp_path / "more")
    shutil.copytree(store / "case_b" / "ctc", tmp_path / "more" / "case_b" / "pd")
    metrics = tmp_path / "more" / "case_b" / "pd" / "metrics.json"
    metrics.write_text(json.dumps({**_json(metrics), "controller": "pd"}), encoding="utf-8")
    extra = cli("check", tmp_path / "more", "--baseline", baseline)
    assert extra.exit_code == 1
    assert "case_b/pd" in extra.stdout and "extra" in extra.stdout


@pytest.mark.slow
def test_a_bad_baseline_is_an_input_error(cli: Cli, store: Path, baseline: Path, tmp_path: Path) -> None:
    broken = tmp_path / "broken.json"
    broken.write_text('{\n  "format": 2,\n  "why": "x",\n  "runs": {"a/b": }\n}\n', encoding="utf-8")
    result = cli("check", store, "--baseline", broken)
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr.startswith(f"{broken}:4:")

    def edit(doc: dict) -> None:
        doc["tolerances"]["rtol"] = -1.0

    bad = _edited(baseline, tmp_path, edit)
    line = next(i for i, text in enumerate(bad.read_text().splitlines(), 1) if '"rtol": -1.0' in text)
    problem = refused(cli("check", store, "--baseline", bad), bad)
    assert problem.text == f"{bad}:{line}:13: tolerances.rtol: must be at least 0 (got -1.0)"
    missing = refused(cli("check", store, "--baseline", tmp_path / "nope.json"), tmp_path / "nope.json")
    assert (missing.place, missing.field, missing.message) == ("1:1", "<root>", "file not found")


@pytest.mark.slow
def test_baseline_takes_tolerances_from_a_file(cli: Cli, store: Path, tmp_path: Path) -> None:
    tolerances = tmp_path / "tolerances.yaml"
    tolerances.write_text(
        "why: measured\nrtol: 1.0e-5\nruns:\n  case_b/ctc: {metrics: {rms_input: {rtol: 0.1}}}\n", encoding="utf-8"
    )
    out = tmp_path / "b.json"
    assert cli("baseline", store, "--tolerances", tolerances, "-o", out).exit_code == 0
    doc = _json(out)
    assert doc["why"] == "measured"
    assert doc["tolerances"]["rtol"] == 1e-5
    assert doc["tolerances"]["runs"] == {"case_b/ctc": {"metrics": {"rms_input": {"rtol": 0.1}}, "dofs": {}}}
    tolerances.write_text("why: measured\nrtol: 1.0e-5\nruns:\n  case_x/ctc: {rtol: 0.1}\n", encoding="utf-8")
    result = cli("baseline", store, "--tolerances", tolerances, "-o", tmp_path / "c.json")
    assert result.exit_code == 2 and "case_x/ctc" in result.stderr
    assert not (tmp_path / "c.json").exists()
    tolerances.write_text("why: measured\nrtol: lots\n", encoding="utf-8")
    result = cli("baseline", store, "--tolerances", tolerances, "-o", tmp_path / "c.json")
    assert result.stderr == f"{tolerances}:2:7: rtol: must be a number, not text (got 'lots')\n"


# -- a run folder is self-contained ------------------------------------------------------------------------


@pytest.mark.slow
def test_a_run_folder_copied_elsewhere_reruns_to_the_same_metrics(cli: Cli, store: Path, tmp_path: Path) -> None:
    moved = tmp_path / "another" / "folder" / "run"
    shutil.copytree(store / "case_b" / "tde_smc", moved)
    _run(cli, moved / "scenario.yaml", "--out", tmp_path / "again")
    again = tmp_path / "again" / "case_b" / "tde_smc"
    assert _json(again / "metrics.json") == _json(moved / "metrics.json")
    before, after = _json(moved / "provenance.json"), _json(again / "provenance.json")
    assert after["scenario_sha256"] == before["scenario_sha256"]
    assert after["robot_sha256"] == before["robot_sha256"]
    assert after["robot_file"] is None  # the rerun read its robot inline


@pytest.mark.slow
def test_provenance_names_the_robot_file_and_hashes_content_only(cli: Cli, tmp_path: Path) -> None:
    inline = _short("case_b", tmp_path, ("tde_smc",))
    text = inline.read_text(encoding="utf-8")
    shutil.copy(ROBOT, tmp_path / "robot.yaml")
    by_path = tmp_path / "by_path.yaml"
    by_path.write_text(text[: text.index("robot:")] + "robot: robot.yaml" + text[text.index("\ninitial:") :])
    _run(cli, by_path, "--out", tmp_path / "by_path")
    _run(cli, inline, "--out", tmp_path / "inline")
    a = _json(tmp_path / "by_path" / "case_b" / "tde_smc" / "provenance.json")
    b = _json(tmp_path / "inline" / "case_b" / "tde_smc" / "provenance.json")
    assert a["robot_file"] == str(tmp_path / "robot.yaml")
    assert a["scenario_sha256"] == b["scenario_sha256"]  # the same content, however the robot is given
    assert a["robot_sha256"] == b["robot_sha256"]


# -- issue 17: the cause first, tolerances refused, a sweep store, hostile names ---------------------------


@pytest.mark.slow
def test_a_changed_gain_is_named_on_the_first_line(cli: Cli, store: Path, baseline: Path, tmp_path: Path) -> None:
    changed = tmp_path / "runs"
    shutil.copytree(store, changed)
    scenario = _short("case_b", tmp_path, ("ctc", "tde_smc"))
    _run(cli, scenario, "--out", changed, "--force", "--set", "controllers.tde_smc.gain.0=0.6")
    result = cli("check", changed, "--baseline", baseline)
    assert result.exit_code == 1, result.output
    lines = result.stdout.splitlines()
    assert lines[0].startswith("case_b/tde_smc: scenario changed: controllers.tde_smc.gain.0 0.5 -> 0.6; ")
    assert "case_b/ctc" not in result.stdout  # its scenario hash changed too, its numbers did not
    assert lines[-1].startswith("FAIL: 1 of 3 runs differ")
    assert max(len(line) for line in lines if str(baseline) not in line) <= 100
    doc = json.loads(cli("check", changed, "--baseline", baseline, "--format", "json").stdout)
    [tde] = [r for r in doc["runs"] if r["run"] == "case_b/tde_smc"]
    assert tde["changes"] == [
        {"field": ["controllers", "tde_smc", "gain", 0], "baseline": 0.5, "now": 0.6, "absent": None, "fields": 1}
    ]
    root = ET.fromstring(cli("check", changed, "--baseline", baseline, "--format", "junit").stdout)
    [failure] = [c.find("failure") for c in root.iter("testcase") if c.find("failure") is not None]
    assert failure.get("message").startswith("scenario changed: controllers.tde_smc.gain.0 0.5 -> 0.6")


@pytest.mark.slow
@pytest.mark.parametrize("command", ["check", "baseline"])
@pytest.mark.parametrize(("option", "value"), [("--atol", "inf"), ("--rtol", "nan"), ("--rtol", "-1e-6")])
def test_tolerance_options_must_be_finite_and_not_negative(
    cli: Cli, store: Path, baseline: Path, tmp_path: Path, command: str, option: str, value: str
) -> None:
    target = ["--baseline", baseline] if command == "check" else ["-o", tmp_path / "b.json"]
    result = cli(command, store, *target, option, value)
    assert result.exit_code == 2 and result.stdout == ""
    shown = {"inf": "inf", "nan": "nan", "-1e-6": "-1e-06"}[value]
    assert result.stderr == f"error: {option} must be a finite number at least 0 (got {shown})\n"
    assert not (tmp_path / "b.json").exists()


@pytest.mark.slow
def test_tolerances_of_an_unknown_dof_are_located_errors(cli: Cli, store: Path, baseline: Path, tmp_path: Path) -> None:
    tolerances = tmp_path / "tolerances.yaml"
    tolerances.write_text(
        "why: measured\ndofs:\n  base_q: {rtol: 0.1}\nruns:\n  case_b/ctc:\n    dofs: {arm9_j1: {rtol: 0.1}}\n"
    )
    result = cli("baseline", store, "--tolerances", tolerances, "-o", tmp_path / "b.json")
    assert result.exit_code == 2 and not (tmp_path / "b.json").exists()
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"{tolerances}:3:3: dofs.base_q: no DOF 'base_q' in any run (it has ")
    assert lines[1].startswith(f"{tolerances}:6:12: runs.case_b/ctc.dofs.arm9_j1: no DOF 'arm9_j1' in run case_b/ctc")
    assert len(lines) == 2

    def edit(doc: dict) -> None:
        doc["tolerances"]["dofs"] = {"base_q": {"rtol": 0.1}}
        doc["tolerances"]["runs"] = {"case_a_ctc_1ms/ctc": {"dofs": {"base_x": {"atol": 1.0}}}}

    bad = _edited(baseline, tmp_path, edit)
    result = cli("check", store, "--baseline", bad)
    assert result.exit_code == 2 and result.stdout == ""
    lines = result.stderr.splitlines()
    assert [line.split(": ", 2)[1] for line in lines] == [
        "tolerances.dofs.base_q",
        "tolerances.runs.case_a_ctc_1ms/ctc.dofs.base_x",
    ]
    assert "case_a_ctc_1ms/ctc diverged: it has no per-DOF values" in lines[1]


@pytest.mark.slow
def test_a_hostile_dof_name_keeps_junit_valid(cli: Cli, store: Path, tmp_path: Path) -> None:
    hostile = "arm1_j1\x1b[31m\x00\x07\ufffe"
    copied = tmp_path / "runs"
    shutil.copytree(store, copied)
    metrics = copied / "case_b" / "ctc" / "metrics.json"
    doc = _json(metrics)
    for key in (k for k in METRICS if k != "momentum_drift"):  # every per-DOF indicator names the same DOFs
        doc[key] = {(hostile if dof == "arm1_j1" else dof): v for dof, v in doc[key].items()}
    metrics.write_text(json.dumps(doc), encoding="utf-8")
    out = tmp_path / "hostile.json"
    assert cli("baseline", copied, "-o", out).exit_code == 0
    for baseline, runs in ((out, store), (tmp_path / "clean.json", copied)):  # hostile in the baseline, then now
        if not baseline.exists():
            assert cli("baseline", store, "-o", baseline).exit_code == 0
        result = cli("check", runs, "--baseline", baseline, "--format", "junit")
        assert result.exit_code == 1
        root = ET.fromstring(result.stdout)  # parses: XML 1.0 cannot hold \x1b or \x00, they are written \\x1b
        text = "".join(root.itertext()) + "".join(
            c.find("failure").get("message") for c in root.iter("testcase") if c.find("failure") is not None
        )
        assert "arm1_j1\\x1b[31m\\x00\\x07\\ufffe" in text
        table = cli("check", runs, "--baseline", baseline)
        assert "\x1b" not in table.stdout and "arm1_j1\\x1b" in table.stdout


@pytest.mark.slow
def test_a_sweep_store_is_baselined_and_checked(cli: Cli, tmp_path: Path) -> None:
    scenario = _short("case_b", tmp_path, ("ctc", "tde_smc"))
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        f"name: mini\nscenario: {scenario.name}\ncontrollers: [ctc, tde_smc]\nstore: metrics\nsamples: 3\n"
        "seed: 1\ndraws:\n  payload.arm1.plant.mass: {uniform: [0.0, 2.0]}\n",
        encoding="utf-8",
    )
    result = cli("sweep", sweep, "-o", tmp_path / "sweeps", "-w", "1", "-q")
    assert result.exit_code == 0, result.output
    out = tmp_path / "mini.json"
    made = cli("baseline", tmp_path / "sweeps" / "mini", "-o", out)
    assert made.exit_code == 0, made.output
    assert made.stdout == f"wrote {out} (6 runs, 3 scenarios)\n"
    doc = _json(out)
    fields = {tuple(path) for variant in doc["scenarios"]["variants"] for path, _ in variant["set"]}
    assert ("payload", "arm1", "plant", "mass") in fields  # what the samples differ in, nothing else
    assert all(path[0] in ("payload", "name") for path in fields), fields
    checked = cli("check", tmp_path / "sweeps" / "mini", "--baseline", out)
    assert checked.exit_code == 0, checked.output
    assert checked.stdout.startswith("ok: 6 runs, ")
