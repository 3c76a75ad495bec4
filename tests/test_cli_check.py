"""`spacectl baseline` / `spacectl check` on real (short) runs, and a run folder that reruns anywhere."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from support.cli import Cli

from spacectl.scenario.load import dump_yaml, resolved_document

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
    assert result.stdout == f"wrote {out} (3 runs)\n"
    return out


def _edited(baseline: Path, tmp_path: Path, edit) -> Path:
    doc = _json(baseline)
    edit(doc)
    out = tmp_path / "edited.json"
    out.write_text(json.dumps(doc, indent=2), encoding="utf-8")
    return out


@pytest.mark.slow
def test_the_baseline_holds_every_indicator_status_and_provenance(store: Path, baseline: Path) -> None:
    doc = _json(baseline)
    assert list(doc["runs"]) == ["case_a_ctc_1ms/ctc", "case_b/ctc", "case_b/tde_smc"]
    tde = doc["runs"]["case_b/tde_smc"]
    stored = _json(store / "case_b" / "tde_smc" / "metrics.json")
    assert tde["metrics"] == {k: stored[k] for k in tde["metrics"]}
    assert set(tde["metrics"]) == {"rms_error", "rms_input", "peak_error", "final_error", "momentum_drift"}
    prov = _json(store / "case_b" / "tde_smc" / "provenance.json")
    assert tde["provenance"]["scenario_sha256"] == prov["scenario_sha256"]
    assert tde["provenance"]["git_commit"] == prov["git_commit"]
    assert doc["runs"]["case_a_ctc_1ms/ctc"] | {"provenance": None} == {
        "status": "diverged",
        "diverged_at": pytest.approx(0.033),
        "samples": 33,
        "metrics": None,
        "provenance": None,
    }
    assert doc["why"] and doc["tolerances"]["rtol"] == 1e-6 and doc["tolerances"]["atol"] == 1e-12


@pytest.mark.slow
def test_unchanged_runs_pass_with_one_line(cli: Cli, store: Path, baseline: Path) -> None:
    result = cli("check", store, "--baseline", baseline)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("ok: 3 runs, ") and result.stdout.count("\n") == 1


@pytest.mark.slow
def test_a_drift_fails_with_the_table_and_the_cause(cli: Cli, store: Path, baseline: Path, tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["runs"]["case_b/tde_smc"]["metrics"]["rms_input"]["arm2_j2"] *= 1.01
        doc["runs"]["case_b/tde_smc"]["provenance"]["scenario_sha256"] = "0" * 64

    result = cli("check", store, "--baseline", _edited(baseline, tmp_path, edit))
    assert result.exit_code == 1, result.output
    lines = result.stdout.splitlines()
    assert lines[0].startswith("FAIL: 1 of 3 runs differ from ")
    [row] = [line for line in lines if "case_b/tde_smc" in line and "rms_input" in line]
    assert "arm2_j2" in row and "-9.90e-03" in row and "rtol 1e-06, atol 1e-12" in row
    assert "case_b/tde_smc: its scenario changed since the baseline (sha256 000000000000 -> " in result.stdout
    loose = cli("check", store, "--baseline", _edited(baseline, tmp_path, edit), "--rtol", "0.02")
    assert loose.exit_code == 0, loose.output


@pytest.mark.slow
def test_junit_parses_with_one_failing_case_per_drifted_run(
    cli: Cli, store: Path, baseline: Path, tmp_path: Path
) -> None:
    def edit(doc: dict) -> None:
        for dof in ("base_x", "arm1_j1"):
            doc["runs"]["case_b/ctc"]["metrics"]["peak_error"][dof] *= 2.0
        doc["runs"]["case_a_ctc_1ms/ctc"]["diverged_at"] = 0.5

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
        doc["runs"]["case_b/ctc"].update(status="diverged", diverged_at=0.01, samples=11, metrics=None)

    result = cli("check", store, "--baseline", _edited(baseline, tmp_path, edit), "--format", "json")
    assert result.exit_code == 1
    [failed] = [r for r in json.loads(result.stdout)["runs"] if not r["passed"]]
    assert failed["run"] == "case_b/ctc"
    assert failed["drifts"][0]["baseline"] == "diverged at t=0.01 s" and failed["drifts"][0]["now"] == "ok"
    missing = cli("check", store / "case_b", "--baseline", baseline, "--format", "markdown")
    assert missing.exit_code == 1
    assert "| case_a_ctc_1ms/ctc | run |  | present | missing |" in missing.stdout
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
    broken.write_text('{\n  "format": 1,\n  "why": "x",\n  "runs": {"a/b": }\n}\n', encoding="utf-8")
    result = cli("check", store, "--baseline", broken)
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr.startswith(f"{broken}:4:")

    def edit(doc: dict) -> None:
        doc["tolerances"]["rtol"] = -1.0

    bad = _edited(baseline, tmp_path, edit)
    line = next(i for i, text in enumerate(bad.read_text().splitlines(), 1) if '"rtol": -1.0' in text)
    result = cli("check", store, "--baseline", bad)
    assert result.exit_code == 2
    assert result.stderr == f"{bad}:{line}:13: tolerances.rtol: must be at least 0 (got -1.0)\n"
    missing = cli("check", store, "--baseline", tmp_path / "nope.json")
    assert (missing.exit_code, missing.stderr) == (2, f"{tmp_path / 'nope.json'}:1:1: <root>: file not found\n")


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
