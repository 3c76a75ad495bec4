"""What spacectl run does once instead of per run, or ahead of time, still gives what it gave (bench_startup.py
measures the time)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from support.fake_runs import DOC, fake_run, prov

from spacectl.files.yamlio import load_yaml, parse_yaml
from spacectl.run import record as record_module
from spacectl.run.record import prepare_recording, record_run
from spacectl.scenario.load import dump_yaml, load_scenario
from spacectl.store import provenance as prov_module
from spacectl.store.runs import SCENARIO_FILE, read_timeseries, write_run

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
CASE_C = ROOT / "scenarios" / "paper" / "case_c.yaml"


@pytest.fixture(scope="module")
def case_c():
    return load_scenario(CASE_C)


def test_document_yaml_is_the_document(case_c) -> None:
    assert case_c.document_yaml == dump_yaml(case_c.document)
    assert parse_yaml(case_c.document_yaml).data == case_c.document


def test_write_run_stores_the_given_dump_or_dumps_the_document(tmp_path: Path) -> None:
    given = write_run(tmp_path, "synthetic", "given", fake_run(), DOC, prov(), document_yaml=dump_yaml(DOC))
    dumped = write_run(tmp_path, "synthetic", "dumped", fake_run(), DOC, prov())
    assert (given / SCENARIO_FILE).read_text() == (dumped / SCENARIO_FILE).read_text()
    assert load_yaml(given / SCENARIO_FILE).data == DOC


def test_every_run_of_a_scenario_stores_its_resolved_document(case_c, tmp_path: Path, monkeypatch) -> None:
    run = fake_run(dofs=case_c.robot.dof_names, nq=case_c.robot.nq)
    monkeypatch.setattr(record_module, "simulate", lambda scenario, controller, **kwargs: run)
    for controller in ("ctc", "tde_smc"):
        path = record_run(case_c, controller, tmp_path, case_c.name, command=["spacectl", "run"]).path
        assert load_yaml(path / SCENARIO_FILE).data == case_c.document


@pytest.fixture
def fresh_facts():
    """The process's cached provenance facts forgotten before and after the test."""

    def forget() -> None:
        for cached in (prov_module.git_state, prov_module._library_versions, prov_module._platform):
            cached.cache_clear()

    forget()
    yield
    forget()


def _git(*args: str) -> str:
    package = Path(prov_module.__file__).parent
    return subprocess.run(["git", "-C", str(package), *args], capture_output=True, text=True, check=True).stdout


def test_prepared_provenance_records_the_checkout_it_runs_from(fresh_facts) -> None:
    if prov_module._git("ls-files", "--error-unmatch", "__init__.py") is None:
        pytest.skip("spacectl does not run from a git checkout here")
    prepare_recording()
    record = prov()
    assert record["git_commit"] == _git("rev-parse", "HEAD").strip()
    assert record["git_dirty"] is bool(_git("status", "--porcelain", "--", ".").strip())
    assert record["libraries"] == prov_module._library_versions()


def test_a_caller_arriving_while_the_facts_are_prepared_gets_them(fresh_facts, monkeypatch) -> None:
    answers = {"ls-files": "__init__.py\n", "rev-parse": "ab" * 20 + "\n", "status": " M spacectl/cli.py\n"}

    def slow_git(*args: str) -> str:
        time.sleep(0.05)  # the preparing thread is still at it when the callers arrive
        return answers[args[0]]

    monkeypatch.setattr(prov_module, "_git", slow_git)
    prepare_recording()
    time.sleep(0.01)
    seen = []
    callers = [threading.Thread(target=lambda: seen.append(prov_module.process_facts()[0])) for _ in range(2)]
    for caller in callers:
        caller.start()
    for caller in callers:
        caller.join()
    assert seen == [{"commit": "ab" * 20, "dirty": True}] * 2


def test_the_first_run_written_while_preparing_stores_its_time_series(tmp_path: Path) -> None:
    """In a fresh process (pyarrow not yet imported), a run written at once after prepare_recording, while its
    thread may still be importing the writer, stores the whole time series."""
    code = (
        f"import sys; sys.path.insert(0, {str(TESTS)!r})\n"
        "from support.fake_runs import DOC, fake_run, prov\n"
        "from spacectl.run.record import prepare_recording\n"
        "from spacectl.store.runs import write_run\n"
        "prepare_recording()\n"
        f"write_run({str(tmp_path)!r}, 'synthetic', 'ctl', fake_run(), DOC, prov())\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120, cwd=ROOT)
    stored = read_timeseries(tmp_path / "synthetic" / "ctl")
    run = fake_run()
    np.testing.assert_array_equal(stored["t"].to_numpy(), run.t)
    np.testing.assert_array_equal(stored[[f"F.{d}" for d in run.dof_names]].to_numpy(), run.F)


def test_commands_over_stored_runs_import_no_kernels() -> None:
    """The CLI's import, and what compare, check and report need, leave numba and the kernels unimported
    (spacectl --help and --version in a fifth of a second); the package's public API still loads them."""
    code = (
        "import sys, spacectl.cli, spacectl.store.runs, spacectl.views.compare, spacectl.views.check\n"
        "import spacectl.views.report.render\n"
        "assert not [m for m in sys.modules if m == 'numba' or m.startswith('numba.')], 'numba imported'\n"
        "assert 'spacectl.sim.loop' not in sys.modules\n"
        "import spacectl\n"
        "spacectl.Robot\n"
        "assert 'numba' in sys.modules and callable(spacectl.simulate)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
