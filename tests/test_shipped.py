"""The files the package carries (spacectl/files/shipped.py): the checkout's scenarios/ and docs/paper.md by
their shipped names, the names on the command line (a bad one is one line, exit 2), and spacectl examples."""

from __future__ import annotations

from pathlib import Path

import pytest
from support.cli import Cli

from spacectl.files.shipped import (
    ShippedNameError,
    input_path,
    paper_text,
    scenarios_root,
    shipped_file,
    shipped_files,
)
from spacectl.scenario.load import resolved_document
from spacectl.store.provenance import scenario_digest

REPO = Path(__file__).resolve().parents[1]


def test_every_file_of_the_checkout_is_shipped_by_its_name() -> None:
    # every YAML file, at any depth: one the names (FOLDER:NAME, one level down) leave out fails here
    in_checkout = {f"{p.parent.name}:{p.stem}": p for p in (REPO / "scenarios").rglob("*.yaml")}
    shipped = shipped_files()
    assert shipped.keys() == in_checkout.keys()
    for name, path in shipped.items():
        assert path.read_bytes() == in_checkout[name].read_bytes(), name
    assert paper_text() == (REPO / "docs" / "paper.md").read_text()


def test_the_wheel_carries_every_shipped_file() -> None:
    """pyproject.toml's package data covers what the names cover (make wheel-test checks the wheel itself)."""
    tomllib = pytest.importorskip("tomllib")
    globs = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["spacectl"]
    package = REPO / "spacectl"
    carried = {path for pattern in globs for path in package.glob(pattern)}
    assert {package / "_data" / "paper.md", *shipped_files().values()} <= carried


def test_names_and_paths() -> None:
    assert input_path("paper:case_c") == scenarios_root() / "paper" / "case_c.yaml"
    assert input_path("paper:case_c.yaml") == input_path("paper:case_c")
    for path in ("scenarios/paper/case_c.yaml", "./paper:case_c", "C:case_c.yaml", "case_c.yaml"):
        assert input_path(path) == Path(path)  # a path stays a path, even one with a colon


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("paper:case_z", "paper:case_z: no shipped file 'case_z' in paper (it has case_a, case_a_ctc_1ms, "),
        ("papers:case_a", "papers:case_a: no shipped folder 'papers' (there are diagnostics, paper, robots, "),
    ],
)
def test_a_bad_name_says_what_there_is(name: str, message: str) -> None:
    with pytest.raises(ShippedNameError) as error:
        shipped_file(name)
    assert str(error.value).startswith(message)


@pytest.mark.parametrize(
    "args",
    [
        ("run", "paper:case_z", "--out", "{out}"),
        ("run", "paper:case_a", "papers:case_b", "--out", "{out}"),
        ("validate", "paper:case_a", "paper:case_z"),
        ("show", "paper:case_z", "-o", "{out}"),
        ("sweep", "sweeps:none", "--out", "{out}"),
        ("urdf", "robots:none", "-o", "{out}"),
    ],
    ids=["run", "run, the second bad", "validate", "show", "sweep", "urdf"],
)
def test_a_bad_name_on_the_command_line_is_one_line_and_exit_2(cli: Cli, args: tuple[str, ...], tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = cli(*(a.format(out=out) for a in args))
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith("error: ") and "no shipped" in line and "Traceback" not in result.output
    assert not out.exists()


def test_a_shipped_name_is_the_shipped_file(cli: Cli) -> None:
    result = cli("validate", "paper:case_a", "robots:paper_dual_arm")
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines() == [f"{shipped_file(n)}: ok" for n in ("paper:case_a", "robots:paper_dual_arm")]
    shown = cli("show", "paper:case_d")
    assert shown.exit_code == 0 and "tde_smc_4ms:" in shown.stdout


def test_examples_lists_every_shipped_file_with_its_description(cli: Cli) -> None:
    result = cli("examples")
    assert result.exit_code == 0, result.output
    names = [line.split()[0] for line in result.stdout.splitlines()]
    assert names == list(shipped_files())
    line = next(x for x in result.stdout.splitlines() if x.startswith("paper:case_a "))
    assert line.split(maxsplit=1)[1] == "Case A: nominal model (Section 4.1)"


def test_examples_copies_that_resolve_as_the_shipped_ones(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "mine"
    result = cli("examples", "-o", out)
    assert result.exit_code == 0, result.output
    copies = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.yaml"))
    assert copies == sorted(f"{n.replace(':', '/')}.yaml" for n in shipped_files())
    # extends and the robot path resolve among the copies: an unchanged copy is the shipped scenario
    for name in ("paper:case_d", "diagnostics:latency_case_c", "studies:heavy_payload"):
        copy = out / f"{name.replace(':', '/')}.yaml"
        assert scenario_digest(resolved_document(copy)) == scenario_digest(resolved_document(shipped_file(name)))


def test_examples_does_not_write_into_a_folder_that_holds_anything(cli: Cli, tmp_path: Path) -> None:
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    result = cli("examples", "-o", tmp_path / "mine")
    assert result.exit_code == 2
    assert result.stderr == f"error: --out {tmp_path / 'mine'} exists and is not an empty folder: nothing was copied\n"
    assert [p.name for p in (tmp_path / "mine").iterdir()] == ["notes.txt"]
    (tmp_path / "empty").mkdir()
    assert cli("examples", "-o", tmp_path / "empty").exit_code == 0
