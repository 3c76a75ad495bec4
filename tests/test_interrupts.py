"""Ctrl-C and SIGTERM during `spacectl run`: a message, exit 128 + signal, no traceback, never a segfault,
only complete runs in the store (through the installed script, in a process of its own)."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest
from support.cli import Cli

from spacectl.run.interrupts import StopRequest
from spacectl.store.runs import RUN_FILES

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"


def start(
    cli: Cli, tmp_path: Path, *scenarios: Path, duration: float = 200.0, grace: float = 10.0
) -> tuple[subprocess.Popen, Path]:
    """`spacectl run` of long versions of ``scenarios``: each run takes seconds, the signals come while they run."""
    out = tmp_path / "runs"
    longer = ("--set", f"simulation.duration={duration}", "--grace", f"{grace:g}")
    proc = cli.popen("run", *scenarios, *longer, "--out", out, "-j", "2")
    first = proc.stderr.readline()  # the kernels' load (or compile) notice: the runs have started
    assert "kernels" in first, first
    time.sleep(0.5)
    return proc, out


def assert_only_complete_runs(out: Path) -> None:
    for run in out.glob("*/*"):
        assert not run.name.startswith("."), f"leftover {run}"
        assert sorted(p.name for p in run.iterdir()) == sorted(RUN_FILES), run


@pytest.mark.slow
def test_two_quick_sigints_exit_130_cleanly(cli: Cli, tmp_path: Path) -> None:
    proc, out = start(cli, tmp_path, PAPER / "case_a.yaml", PAPER / "case_b.yaml")
    proc.send_signal(signal.SIGINT)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, (proc.returncode, stderr)
    assert "interrupted (SIGINT)" in stderr and "Traceback" not in stderr, stderr
    assert "not run" in stderr  # case_b's runs never started
    assert_only_complete_runs(out)


@pytest.mark.slow
def test_sigterm_lets_runs_in_progress_finish_and_exits_143(cli: Cli, tmp_path: Path) -> None:
    # four TDE-SMC runs of about a second; a grace long enough for a loaded machine (the default is 10 s)
    proc, out = start(cli, tmp_path, PAPER / "case_d.yaml", duration=40.0, grace=300.0)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=360)
    assert proc.returncode == 143, stderr
    stored = list(out.glob("*/*"))
    assert len(stored) == 2, stderr  # the two in progress finished and were stored; the others never started
    assert_only_complete_runs(out)


def test_stop_request_escalates() -> None:
    stop = StopRequest(grace=60.0)
    assert not stop.no_new_runs() and not stop.abandon()
    stop.receive(signal.SIGTERM)
    assert stop.no_new_runs() and not stop.abandon() and stop.exit_code == 143
    stop.receive(signal.SIGINT)
    assert stop.abandon() and stop.exit_code == 143  # the first signal decides the status
    patient = StopRequest(grace=0.0)
    patient.receive(signal.SIGINT)
    time.sleep(0.01)
    assert patient.abandon()  # past the grace period
