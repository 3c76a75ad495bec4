"""One way to run: spacectl.run_scenarios from Python into a store that spacectl report and compare read,
one status enum, one table of exit codes."""

from __future__ import annotations

import ast
import json
import signal
from pathlib import Path

import pytest
from support.cli import Cli

import spacectl
from spacectl.files.errors import SpacectlFileError
from spacectl.run.exits import MEANING, Exit, for_runs, help_text, interrupted, table
from spacectl.run.interrupts import StopRequest
from spacectl.run.plan import PlanError
from spacectl.sim.result import Status
from spacectl.store.runs import RUN_FILES, read_metrics

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "spacectl"
CASE_A = REPO / "scenarios" / "paper" / "case_a.yaml"


def short_case(tmp_path: Path, name: str = "short_a") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        f"extends: {CASE_A}\nname: {name}\nsimulation: {{duration: 0.05}}\ntrajectory: {{duration: 0.05}}\n"
    )
    return path


def test_runs_from_python_are_a_store_that_report_and_compare_read(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "runs"
    outcomes = spacectl.run_scenarios(short_case(tmp_path), out=out, controllers=["tde_smc", "ctc"], jobs=2)
    assert [(o.name, o.controller, o.status) for o in outcomes] == [
        ("short_a", "ctc", Status.OK),
        ("short_a", "tde_smc", Status.OK),
    ]  # in the scenario's order of controllers, whatever the order asked
    for o in outcomes:
        path = Path(o.path)
        assert path == out / "short_a" / o.controller
        assert sorted(p.name for p in path.iterdir()) == sorted(RUN_FILES)
        assert o.metrics == read_metrics(path) and o.max_rms_error == max(o.metrics["rms_error"].values())
        assert o.error is None and o.wall_time is not None and o.wall_time > 0.0

    report = cli("report", out, "-o", tmp_path / "report.md")
    assert report.exit_code == 0, report.output
    assert "short_a" in (tmp_path / "report.md").read_text()
    compared = cli("compare", out, "--format", "json")
    assert compared.exit_code == 0, compared.output
    rows = json.loads(compared.stdout)["runs"]
    assert sorted((r["scenario"], r["controller"]) for r in rows) == [("short_a", "ctc"), ("short_a", "tde_smc")]


def test_a_stored_run_is_kept_unless_forced_and_a_loaded_scenario_runs_too(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    scenario = spacectl.load_scenario(short_case(tmp_path))
    (first,) = spacectl.run_scenarios(scenario, out=out, controllers=["tde_smc"])
    before = (Path(first.path) / "provenance.json").read_bytes()
    (again,) = spacectl.run_scenarios([scenario], out=out, controllers=["tde_smc"])
    assert (again.status, again.path, again.metrics) == (Status.EXISTS, first.path, None)
    assert (Path(first.path) / "provenance.json").read_bytes() == before
    assert for_runs([first.status, again.status]) is Exit.EXISTS
    (forced,) = spacectl.run_scenarios(scenario, out=out, controllers=["tde_smc"], force=True)
    assert forced.status is Status.OK and forced.metrics == first.metrics
    assert (Path(first.path) / "provenance.json").read_bytes() != before


def test_what_cannot_be_planned_raises_before_anything_runs(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    short = short_case(tmp_path)
    with pytest.raises(PlanError, match="unknown controller 'nope'"):
        spacectl.run_scenarios(short, out=out, controllers=["nope"])
    other = tmp_path / "other"
    other.mkdir()
    with pytest.raises(PlanError, match="both define the scenario 'short_a'"):
        spacectl.run_scenarios([short, short_case(other)], out=out)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(PlanError, match="is not a directory"):
        spacectl.run_scenarios(short, out=blocker)
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"extends: {CASE_A}\nname: bad\nsimulation: {{max_error: -1.0}}\n")
    with pytest.raises(SpacectlFileError, match="max_error"):
        spacectl.run_scenarios([short, bad], out=out)
    assert not out.exists()


def test_exit_codes_are_the_table() -> None:
    assert [(int(code), code.name) for code in Exit] == [(0, "OK"), (1, "FAILED"), (2, "INVALID"), (3, "EXISTS"),
                                                         (128, "INTERRUPTED")]  # fmt: skip
    assert Exit.BROKEN is Exit.INVALID and set(MEANING) == set(Exit)
    assert table()[-1][0] == "130 (143)"
    assert for_runs([Status.OK, Status.OK]) is Exit.OK
    assert for_runs([Status.OK, Status.EXISTS]) is Exit.EXISTS
    for bad in (Status.DIVERGED, Status.ERROR, Status.NOT_RUN, Status.ABANDONED):
        assert for_runs([Status.EXISTS, bad]) is Exit.FAILED
    stop = StopRequest()
    stop.signals.append(signal.SIGTERM)
    assert stop.exit_code == interrupted(signal.SIGTERM) == 143


def test_the_help_says_the_table(cli: Cli) -> None:
    shown = cli("--help")
    assert shown.exit_code == 0
    assert " ".join(help_text().split()) in " ".join(shown.stdout.replace("│", " ").split())
    codes = {code for code, _ in table()} | {"130", "143"}
    for command in ("run", "sweep", "check"):
        text = " ".join(cli(command, "--help").stdout.replace("│", " ").split())
        said = [w.strip(",();") for part in text.split("Exits ")[1:] for w in part.split(".")[0].split()]
        numbers = {w for w in said if w.isdigit()}
        assert numbers and numbers <= codes, (command, numbers)


def _modules() -> list[tuple[Path, ast.Module]]:
    return [(path, ast.parse(path.read_text(), str(path))) for path in sorted(PACKAGE.rglob("*.py"))]


def test_statuses_and_exit_codes_are_defined_once() -> None:
    """No module names a status string or exits with a number of its own: Status and Exit are the only ones."""
    statuses = {s.value for s in Status}
    found = []
    for path, tree in _modules():
        where = path.relative_to(PACKAGE)
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign | ast.AnnAssign) and where != Path("sim/result.py"):
                value = node.value
                if isinstance(value, ast.Constant) and value.value in statuses:
                    found.append(f"{where}:{node.lineno}: a status named again")
            exits = isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None)) == "Exit"
            if exits and any(isinstance(a, ast.Constant) and isinstance(a.value, int) for a in node.args):
                found.append(f"{where}:{node.lineno}: an exit status as a number")
    assert not found, found
