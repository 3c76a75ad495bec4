"""The wheel test: the package works installed, with no checkout at hand. A wheel built from this checkout is
installed into a fresh virtual environment outside it (pip fetches the dependencies, from its cache when it
can); from a folder outside the checkout, that installation runs a shipped paper case by its name and writes
the report, which must have its paper section (recognised by the digests of the scenarios the wheel carries,
with the paper's text the wheel carries).

It takes a minute or two (the installation, and the cold compile of the kernels in their new place), so it
runs where it is asked for: ``make wheel-test`` (``SPACECTL_WHEEL_TEST=1``), which CI runs (.ci/run).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ENABLE = "SPACECTL_WHEEL_TEST"
OFFLINE = (
    "No matching distribution found",
    "Could not find a version that satisfies",
    "Failed to establish a new connection",
    "Temporary failure in name resolution",
    "Network is unreachable",
)
"""What pip says when it cannot fetch a package: the test is then skipped, not failed."""
NOT_SOURCES = {".git", ".venv", "build", "dist", "spacectl.egg-info", ".pytest_cache", ".ruff_cache", "runs", "sweeps"}
"""What the copy of the checkout that the wheel is built from leaves out at its top: generated, not sources."""


def _not_sources(folder: str, names: list[str]) -> set[str]:
    """For :func:`shutil.copytree`: :data:`NOT_SOURCES` at the top of the checkout, ``__pycache__`` anywhere."""
    return ({"__pycache__"} | (NOT_SOURCES if Path(folder) == REPO else set())) & set(names)


WHERE = (
    "import spacectl.files.shipped as s; print(s.__file__); print(s.data_root()); print(*s.shipped_files(), sep='\\n')"
)
"""Where the installed spacectl imports from, its data folder, and the shipped names it has, a line each."""

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        os.environ.get(ENABLE) != "1", reason=f"builds and installs a wheel (minutes): make wheel-test ({ENABLE}=1)"
    ),
]


def _run(args: list[str | Path], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=900)


def _pip(args: list[str | Path], cwd: Path, env: dict[str, str]) -> None:
    """Run pip; skip the test when pip could not fetch what it needs, fail on any other error."""
    done = _run(args, cwd, env)
    if done.returncode != 0:
        output = done.stdout + done.stderr
        if any(sign in output for sign in OFFLINE):
            pytest.skip(f"pip cannot fetch the build or runtime dependencies: {output.strip().splitlines()[-1]}")
        pytest.fail(f"{' '.join(map(str, args))} exited {done.returncode}:\n{output}")


def test_the_installed_wheel_runs_a_paper_case_and_reports_it(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", ENABLE)}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")  # not the shared cache: this copy's paths are new
    wheels, venv, elsewhere = tmp_path / "wheels", tmp_path / "venv", tmp_path / "elsewhere"
    elsewhere.mkdir()
    # built from a copy of the sources: setuptools' build/ in the checkout may hold modules deleted since
    source = tmp_path / "source"
    shutil.copytree(REPO, source, symlinks=True, ignore=_not_sources)
    _pip([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", wheels, source], elsewhere, env)
    (wheel,) = wheels.glob("spacectl-*.whl")
    assert _run([sys.executable, "-m", "venv", "--without-pip", venv], elsewhere, env).returncode == 0
    install = ["install", "--quiet", "--no-compile", wheel]  # this pip, working for the new environment
    _pip([sys.executable, "-m", "pip", "--python", venv / "bin" / "python", *install], elsewhere, env)

    where = _run([venv / "bin" / "python", "-c", WHERE], elsewhere, env)
    assert where.returncode == 0, where.stderr
    module, data, *names = where.stdout.splitlines()
    module, data = Path(module), Path(data)
    site = venv / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    assert module.is_relative_to(site) and not module.resolve().is_relative_to(REPO), module
    assert data == site / "spacectl" / "_data" and not data.is_symlink()  # copies, not the checkout's links
    assert sorted(names) == sorted(f"{p.parent.name}:{p.stem}" for p in (REPO / "scenarios").glob("*/*.yaml"))
    assert (data / "paper.md").read_text() == (REPO / "docs" / "paper.md").read_text()
    vendor = sorted(p.relative_to(REPO / "scenarios") for p in (REPO / "scenarios" / "robots" / "vendor").rglob("*"))
    assert vendor and all((data / "scenarios" / p).exists() for p in vendor)  # the URDF files and their licenses

    spacectl = venv / "bin" / "spacectl"
    ran = _run([spacectl, "run", "paper:case_a", "--out", "runs", "--quiet"], elsewhere, env)
    assert ran.returncode == 0, ran.stderr
    for name in ("r.html", "r.md"):
        reported = _run([spacectl, "report", "runs", "-o", name], elsewhere, env)
        assert reported.returncode == 0, reported.stderr
    html, md = (elsewhere / "r.html").read_text(), (elsewhere / "r.md").read_text()
    case = "case_a: the shipped paper:case_a, scenarios/paper/case_a.yaml"
    assert '<section id="paper">' in html and case in html and "Ours beside the paper&#39;s Table 4" in html
    assert "## The paper's cases" in md and case in md and "#### The paper, as spacectl reads it" in md
    assert "The paper, as spacectl reads it" in html  # docs/paper.md, from the wheel
    claim = "Case A: both SMCs are 1-2 orders of magnitude more accurate than CTC."  # its controllers found
    assert claim in html and claim in md
