"""The runtime install (``pip install spacectl``, no test extra) needs neither PyYAML nor scipy: no module of
the package imports them at import time, and a run of every built-in controller and its report never reach
them. The compiled kernels and laws multiply matrices with loops, not numba's ``@``, whose BLAS is scipy's:
with scipy refused, numba finds no BLAS, and CTC and CTC-SMC would abort if they used it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TEST_ONLY = ("yaml", "scipy")  # not runtime dependencies (pyproject.toml)

# Refuses the test-only packages as if they were not installed, imports every module of spacectl, then runs
# the CLI with the arguments given.
_WITHOUT_TEST_EXTRA = f"""
import importlib, importlib.abc, pkgutil, runpy, sys

class Refuse(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {TEST_ONLY!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}} (a test dependency)")
        return None

sys.meta_path.insert(0, Refuse())
import spacectl
for module in pkgutil.walk_packages(spacectl.__path__, "spacectl."):
    importlib.import_module(module.name)
sys.argv = ["spacectl", *sys.argv[1:]]
runpy.run_module("spacectl.cli", run_name="__main__")
"""


def without_test_extra(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", _WITHOUT_TEST_EXTRA, *map(str, args)], capture_output=True, text=True, timeout=600
    )


@pytest.mark.slow
def test_run_and_report_need_neither_pyyaml_nor_scipy(tmp_path: Path) -> None:
    short = tmp_path / "short.yaml"
    short.write_text(
        f"extends: {REPO / 'scenarios' / 'paper' / 'case_a.yaml'}\n"
        "simulation: {duration: 0.05}\ntrajectory: {duration: 0.05}\n"
    )
    run = without_test_extra("run", short, "--out", tmp_path / "runs", "--quiet")  # ctc, ctc_smc, tde_smc
    assert run.returncode == 0, run.stderr
    report = without_test_extra("report", tmp_path / "runs", "-o", tmp_path / "r.html")
    assert report.returncode == 0, report.stderr
    assert (tmp_path / "r.html").read_text().count("<svg") >= 1


def test_the_refusal_works() -> None:
    """The check above can fail: a module that imports yaml is refused."""
    probe = subprocess.run(
        [sys.executable, "-c", _WITHOUT_TEST_EXTRA.replace("import spacectl\n", "import yaml\nimport spacectl\n")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert probe.returncode == 1 and "No module named 'yaml' (a test dependency)" in probe.stderr
