"""Inputs that validate in shape but would need unbounded work, or would measure nothing, are refused
before anything runs: a located line per problem, exit 2, nothing written, and quickly (through the real CLI)."""

from __future__ import annotations

from pathlib import Path

import pytest
from support.cli import Cli

from spacectl.schema.robot import MAX_NAME_LENGTH

REPO = Path(__file__).resolve().parents[1]
CASE_A = REPO / "scenarios" / "paper" / "case_a.yaml"
TIMEOUT = 60.0  # a generous bound: each of these is refused in about a second

NOISE = "disturbances:\n  - dofs: [base_x]\n    noise: {std: 0.1, dt: %s}\n"

CASES = [
    # (what, YAML added to a file extending case_a, the field of the one problem, words in its message)
    ("RK4 substeps per period", "simulation: {max_step: 1.0e-12}\n", "simulation.max_step", "RK4 steps per period"),
    ("samples to preallocate", "simulation: {duration: 1.0e+5}\n", "simulation.duration", "floats"),
    ("noise table", NOISE % "1.0e-8", "disturbances.0.noise.dt", "noise tables would hold"),
    ("noise table, tiny dt", NOISE % "1.0e-12", "disturbances.0.noise.dt", "noise tables would hold"),
    (
        "period longer than the simulation",
        "simulation: {duration: 0.5}\ntrajectory: {duration: 0.5}\ncontrollers: {tde_smc: {period: 0.6}}\n",
        "controllers.tde_smc.period",
        "longer than the simulation",
    ),
    ("trajectory shorter than a few periods", "trajectory: {duration: 1.0e-300}\n", "trajectory.duration", "a step"),
    (
        "overflowing base position",
        "initial: {base: {position: [1.0e+200, 1.5]}}\n",
        "initial.base.position.0",
        "m from",
    ),
    ("name too long for a folder", f"name: {'n' * 238}\n", "name", f"at most {MAX_NAME_LENGTH} characters"),
]


@pytest.mark.slow
@pytest.mark.parametrize(("what", "extra", "field", "words"), CASES, ids=[c[0] for c in CASES])
def test_refused_before_running(cli: Cli, tmp_path: Path, what: str, extra: str, field: str, words: str) -> None:
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"extends: {CASE_A}\n{extra}")
    out = tmp_path / "runs"
    for command in (["validate", scenario], ["run", scenario, "--out", out, "--quiet"]):
        done = cli.process(*command, timeout=TIMEOUT)
        assert done.exit_code == 2, (what, done.stdout, done.stderr)
        lines = done.stderr.strip().splitlines()  # one line per problem, all at the field to change
        assert lines and all(line.startswith(f"{scenario}:") and f": {field}: " in line for line in lines), lines
        assert any(words in line for line in lines), lines
        assert len(lines) <= 2, lines
        assert "Traceback" not in done.stderr
    assert not out.exists()


@pytest.mark.slow
def test_raised_limit_is_honoured(cli: Cli, tmp_path: Path) -> None:
    """A user who means it raises the limit in the scenario; the check then passes."""
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        f"extends: {CASE_A}\nsimulation: {{max_step: 1.0e-8, limits: {{substeps: 100000, steps: 1000000000000}}}}\n"
    )
    done = cli.process("validate", scenario, timeout=TIMEOUT)
    assert done.exit_code == 0, done.stderr  # up to 1e5 substeps per period and 4e9 RK4 steps: allowed
    assert done.stdout.strip() == f"{scenario}: ok"


def test_validate_reads_each_file_once(cli: Cli, monkeypatch: pytest.MonkeyPatch) -> None:
    """The scenario, each file it extends and its robot are read and parsed once each."""
    from spacectl.files import yamlio

    reads: list[str] = []
    read = yamlio._read_text
    monkeypatch.setattr(yamlio, "_read_text", lambda path, shown: reads.append(shown) or read(path, shown))
    case_c = REPO / "scenarios" / "paper" / "case_c.yaml"
    assert cli("validate", case_c).exit_code == 0
    assert sorted(Path(r).name for r in reads) == ["case_a.yaml", "case_b.yaml", "case_c.yaml", "paper_dual_arm.yaml"]
