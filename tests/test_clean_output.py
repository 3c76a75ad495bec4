"""Clean output (issue 11 item 5): one line per problem whatever the input, no numpy warnings on stderr, a
run whose indicators overflow stored as diverged with the time, XML-safe names in the URDF and MJCF."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli
from support.fake_runs import DOC, fake_run, prov
from support.refusals import refused

from spacectl.files.errors import Problem, one_line
from spacectl.sim.metrics import metrics, overflow_time
from spacectl.store.runs import read_metrics, write_run

REPO = Path(__file__).resolve().parents[1]
ROBOT = REPO / "scenarios" / "robots" / "paper_dual_arm.yaml"


def test_control_characters_are_escaped_in_a_problem() -> None:
    problem = Problem("dir\n/f.yaml", 3, 4, "base.bad\nkey\x00", "got 'a\rb\x1b[31m'\u2028")
    assert str(problem) == "dir\\n/f.yaml:3:4: base.bad\\nkey\\x00: got 'a\\rb\\x1b[31m'\\u2028"
    assert one_line("plain text, é and ü") == "plain text, é and ü"  # only control characters change


@pytest.mark.parametrize("command", ["validate", "urdf", "mjcf"])
def test_a_key_with_a_newline_or_nul_is_reported_on_one_line(cli: Cli, tmp_path: Path, command: str) -> None:
    text = ROBOT.read_text().replace("  mass: 400.0\n", '  mass: 400.0\n  "bad\\nkey\\x00": 1\n', 1)
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    out = tmp_path / "robot.xml"
    problem = refused(cli(command, path, *(["-o", out] if command != "validate" else [])), path, out)
    assert problem.text == f"{path}:11:3: base.bad\\nkey\\x00: unknown field"


@pytest.mark.parametrize("name", ["paper\\x01arm", "paper\\narm", "a<b>&c"])
def test_robot_names_that_are_not_xml_safe_are_refused(cli: Cli, tmp_path: Path, name: str) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text(ROBOT.read_text().replace("name: paper_dual_arm", f'name: "{name}"'))
    for command in ("urdf", "mjcf"):
        out = tmp_path / f"{command}.xml"
        problem = refused(cli(command, path, "-o", out), path, out)
        assert problem.text.startswith(f"{path}:6:7: name: must match the pattern")


def test_overflowing_indicators_are_a_divergence_with_its_time() -> None:
    run = fake_run(n=40)
    e = run.e.copy()
    e[25:, 1] = 1e160  # finite samples whose squares are not
    object.__setattr__(run, "e", e)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning may escape
        assert overflow_time(run) == pytest.approx(run.t[25])
        m = metrics(run)
    assert (m.status, m.diverged_at, m.rms_error) == ("diverged", pytest.approx(0.025), None)


def test_overflowing_metrics_are_stored_as_diverged(tmp_path: Path) -> None:
    run = fake_run()
    object.__setattr__(run, "F", run.F * 1e200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path = write_run(tmp_path, "synthetic", "ctl", run, DOC, prov())
    m = read_metrics(path)
    assert (m["status"], m["diverged_at"], m["rms_input"]) == ("diverged", 0.0, None)


@pytest.mark.slow
def test_run_whose_metrics_overflow_is_diverged_with_no_warnings(cli: Cli, tmp_path: Path) -> None:
    """A constant 1e150 N on the base: the state stays finite for the run, the RMS of Eq. 43 does not."""
    scenario = tmp_path / "overflow.yaml"
    scenario.write_text(
        f"name: overflow\nextends: {REPO / 'scenarios' / 'paper' / 'case_a.yaml'}\n"
        "disturbances:\n- dofs: [base_x]\n  constant: 1.0e+150\n"
        "simulation: {duration: 0.05, max_error: 1.0e+300}\ncontrollers: {ctc: null, ctc_smc: null}\n"
    )
    out = tmp_path / "runs"
    result = cli.process("run", scenario, "--out", out, "--quiet", timeout=300)
    assert result.exit_code == 1, result.stderr  # a diverged run
    assert "Warning" not in result.stderr and "Traceback" not in result.stderr, result.stderr
    m = json.loads((out / "overflow" / "tde_smc" / "metrics.json").read_text())
    assert m["status"] == "diverged" and 0.0 <= m["diverged_at"] <= 0.05 and m["rms_error"] is None
    assert np.isfinite(m["diverged_at"])
