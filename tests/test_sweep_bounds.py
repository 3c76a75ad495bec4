"""Bounded sweeps: the samples counted against ``limits.samples`` before they are built, a large sweep checked
per structure, what ``validate`` says of a sweep, axes that reach from: copies, and the smaller located errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from support.cli import Cli
from test_sweep import MASS, sweep_file

from spacectl.files.errors import SpacectlFileError
from spacectl.run import expand
from spacectl.run.expand import FULL_CHECK, Sample, load_sweep, representatives
from spacectl.scenario.load import ScenarioSource
from spacectl.schema.sweep import MAX_SAMPLES


def first_problem(cli: Cli, path: Path) -> str:
    result = cli("validate", path)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    return result.stderr.splitlines()[0]


# -- the limit ------------------------------------------------------------------------------------------


def test_a_grid_of_1e12_points_is_refused_before_it_is_built(cli: Cli, tmp_path: Path) -> None:
    axes = "".join(f"  controllers.tde_smc.gain.{i % 9}{'.x' * (i // 9)}: [{', '.join(map(str, range(10)))}]\n"
                   for i in range(12))  # fmt: skip
    path = sweep_file(tmp_path, f"grid:\n{axes}")
    assert first_problem(cli, path) == (
        f"{path}:4:3: grid: the grid's 12 axes (10 x 10 x 10 x 10 x 10 x 10 x 10 x 10 x ...) make 1000000000000 "
        f"points, over the limit {MAX_SAMPLES} (raise limits.samples in the sweep file if you mean it)"
    )


@pytest.mark.slow
def test_unbounded_sweeps_are_one_line_each_in_a_real_process(cli: Cli, tmp_path: Path) -> None:
    """What ended in MemoryError after 2.7 GB, and what validated silently for 40 minutes."""
    axes = "".join(f"  a{i}: [{', '.join(map(str, range(10)))}]\n" for i in range(12))
    grid = sweep_file(tmp_path, f"grid:\n{axes}", name="grid")
    draws = sweep_file(tmp_path, f"samples: 1000000\ndraws:\n  {MASS}: {{uniform: [10, 16]}}\n", name="draws")
    result = cli.process("validate", grid, draws)
    assert result.exit_code == 2, result.output
    lines = result.stderr.splitlines()
    assert [line.split(": ", 2)[:2] for line in lines] == [[f"{grid}:4:3", "grid"], [f"{draws}:3:10", "samples"]]
    assert all("raise limits.samples in the sweep file" in line for line in lines)
    assert result.stdout == ""


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        (
            f"samples: 1000000\ndraws:\n  {MASS}: {{uniform: [10, 16]}}\n",
            f"tiny.yaml:3:10: samples: 1000000 samples, over the limit {MAX_SAMPLES} (raise limits.samples",
        ),
        (
            f"samples: 60\ngrid:\n  {MASS}: [12, 13]\ndraws:\n  controllers.tde_smc.lambda: {{uniform: [4, 6]}}\n"
            "limits: {samples: 100}\n",
            "tiny.yaml:3:10: samples: 2 grid points x 60 draws make 120 samples, over the limit 100",
        ),
    ],
)
def test_the_draws_are_counted_with_the_grid(cli: Cli, tmp_path: Path, body: str, expected: str) -> None:
    assert expected in first_problem(cli, sweep_file(tmp_path, body))


def test_a_raised_limit_lets_the_sweep_through(tmp_path: Path) -> None:
    body = f"samples: 60\ngrid:\n  {MASS}: [12, 13]\ndraws:\n  controllers.tde_smc.lambda: {{uniform: [4, 6]}}\n"
    with pytest.raises(SpacectlFileError, match="over the limit 100 "):
        load_sweep(sweep_file(tmp_path, body + "limits: {samples: 100}\n"))
    sweep, _ = load_sweep(sweep_file(tmp_path, body + "limits: {samples: 120}\n"))
    assert len(sweep.samples) == 120


# -- a large sweep, checked per structure ----------------------------------------------------------------


def test_representatives_are_each_structures_first_and_extremes() -> None:
    values = [(13.0, "a"), (11.0, "a"), (15.0, "b"), (17.0, "a"), (float("inf"), "b"), (12.0, "b"), (14.0, "a")]
    samples = [Sample(f"s{i}", {"m": m, "k": k}) for i, (m, k) in enumerate(values)]
    chosen = [s.id for s in representatives(samples)]
    # a: first s0, smallest s1, largest s3; b: first s2 (also its largest finite), smallest s5, inf s4
    assert chosen == ["s0", "s1", "s2", "s3", "s4", "s5"]
    ints = [Sample(f"s{i}", {"n": n}) for i, n in enumerate([3, 10**400, 2, 5])]  # no float overflow
    assert [s.id for s in representatives(ints)] == ["s0", "s1", "s2"]


def count_loads(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    loads: list[int] = []
    original = ScenarioSource.load

    def counted(self, overrides=None):
        loads.append(1)
        return original(self, overrides)

    monkeypatch.setattr(ScenarioSource, "load", counted)
    return loads


def test_a_large_sweep_is_resolved_per_structure_not_per_sample(tmp_path: Path, monkeypatch) -> None:
    n = FULL_CHECK + 500
    body = (
        f"controllers: [tde_smc]\nsamples: {n}\ndraws:\n  {MASS}: {{uniform: [10, 16]}}\n"
        "  controllers.tde_smc.switching: {choice: [sat, sgn]}\n"
    )
    loads = count_loads(monkeypatch)
    sweep, _ = load_sweep(sweep_file(tmp_path, body))
    assert len(sweep.samples) == n
    assert 2 <= len(loads) <= 2 * 3  # two structures (sat, sgn), each its first and the mass's extremes


def test_a_bad_value_anywhere_in_a_large_sweep_is_found(tmp_path: Path, monkeypatch) -> None:
    """A mass drawn below 0 in a few samples only, and an infinite lambda in one: found at their extremes."""
    n = FULL_CHECK + 500
    body = f"controllers: [tde_smc]\nsamples: {n}\nseed: 3\ndraws:\n  {MASS}: {{normal: [3.0, 1.0]}}\n"
    path = sweep_file(tmp_path, body)
    loads = count_loads(monkeypatch)
    with pytest.raises(SpacectlFileError) as info:
        load_sweep(path)
    assert len(loads) <= 3
    sweep_draws = expand._expand(expand.validate_model(expand.SweepFile, expand.load_yaml(path), path))
    lowest = min(sweep_draws, key=lambda s: s.values[MASS])
    assert lowest.values[MASS] <= 0.0
    assert [str(p) for p in info.value.problems] == [
        f"{path}:7:3: {MASS}: must be greater than 0 (got {lowest.values[MASS]}) (sample {lowest.id})"
    ]


# -- validate, from: copies, the smaller errors ------------------------------------------------------------


def test_validate_says_how_many_runs_a_sweep_makes(cli: Cli, tmp_path: Path) -> None:
    body = f"controllers: [ctc, tde_smc]\nsamples: 3\ndraws:\n  {MASS}: {{uniform: [10, 16]}}\n"
    body += "grid:\n  controllers.tde_smc.lambda: [4.0, 6.0]\n"
    path = sweep_file(tmp_path, body)
    result = cli("validate", path)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith(f"{path}: ok: 6 samples x 2 controllers = 12 runs, about ")
    assert result.stdout.rstrip().endswith("in the store (store: metrics)")


def test_an_axis_on_a_controller_left_out_reaches_the_copies_of_it(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, "controllers: [fast]\ngrid:\n  controllers.tde_smc.lambda: [4.0, 6.0]\n")
    base = path.parent / "base.yaml"
    base.write_text(base.read_text() + "controllers:\n  fast: {from: tde_smc, period: 0.0005}\n")
    sweep, source = load_sweep(path)
    assert sweep.controllers == ("fast",)
    lambdas = [source.load(sweep.overrides(s)).document["controllers"]["fast"]["lambda"] for s in sweep.samples]
    assert lambdas == [4.0, 6.0]
    path.write_text(path.read_text().replace("controllers.tde_smc.lambda", "controllers.tde_smc.period"))
    assert first_problem(cli, path) == (  # fast sets its own period: the axis would reach nothing
        f"{path}:5:3: grid.controllers.tde_smc.period: controller 'tde_smc' is not among the sweep's "
        "controllers, nor copied by one of them"
    )


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        (
            f"samples: 3\ndraws:\n  {MASS}: {{uniform: [-1e308, 1e308]}}\n",
            "tiny.yaml:5:28: draws.plant.links.arm1.3.mass: uniform: [a, b] needs a width b - a that is a finite "
            "number (this one overflows)",
        ),
        (
            f"samples: 50\ndraws:\n  {MASS}: {{normal: [1e308, 1e308]}}\n",
            f"tiny.yaml:5:3: {MASS}: must be a finite number",
        ),
        (
            "controllers: [ctc, tde_smc, ctc]\ngrid:\n  seed: [1]\n",
            "tiny.yaml:3:29: controllers.2: 'ctc' is listed twice (first as item 0)",
        ),
    ],
)
def test_the_smaller_errors_are_located(cli: Cli, tmp_path: Path, body: str, expected: str) -> None:
    line = first_problem(cli, sweep_file(tmp_path, body))
    assert line.startswith(str(tmp_path / "tiny.yaml")), line
    assert expected in line, line
