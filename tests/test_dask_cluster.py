"""Dask as a real cluster: a scheduler and two workers started with Dask's own command line (``dask
scheduler``, ``dask worker``), each process in a folder of its own with its own TMPDIR, and ``spacectl sweep
--scheduler tcp://...`` as a user types it. The workers write nothing of the store and open no file of the
client (an audit hook in each, tests/support/audit); a worker killed by SIGKILL mid-sweep, or the client
killed and the sweep resumed, still gives every run once, with the metrics of a local run of the sweep; a
SIGTERM to the client stops the runs on the workers between two chunks, and --resume makes them."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from support.cli import Cli

from spacectl.store import sweep_table
from spacectl.store.runs import PROVENANCE_FILE, RUN_FILES, is_run_dir
from spacectl.store.sweep import MANIFEST, read_manifest

REPO = Path(__file__).resolve().parents[1]
AUDIT = Path(__file__).resolve().parent / "support" / "audit"
DASK = Path(sys.executable).parent / "dask"
WAIT = 300.0  # s: a generous bound on anything a test waits for (a loaded machine)
STOPPED = 10.0  # s: a task asked to stop ends within this (in well under a second on a quiet machine)
SAMPLES, CONTROLLERS = 8, ("ctc_smc", "tde_smc")

pytestmark = pytest.mark.slow


def client_files(
    folder: Path, store: str, duration: float = 0.5, samples: int = SAMPLES, controllers: tuple[str, ...] = CONTROLLERS,
    max_step: float = 1e-3,
) -> Path:  # fmt: skip
    """The client's files, in ``folder`` alone: the paper's scenarios and robot copied, a shortened Case C
    over them (RK4 steps of ``max_step``) and a sweep of link-3 mass draws stored as ``store`` (full: a
    folder per run, shipped back from the workers; metrics: the sweep's rows); returns the sweep file."""
    shutil.copytree(REPO / "scenarios" / "paper", folder / "paper")
    shutil.copytree(REPO / "scenarios" / "robots", folder / "robots")
    (folder / "base.yaml").write_text(
        f"name: short\nextends: paper/case_c.yaml\nsimulation: {{duration: {duration}, max_step: {max_step:.1e}}}\n"
        f"trajectory: {{duration: {duration}}}\n"
    )
    path = folder / "mc.yaml"
    path.write_text(
        f"name: mc\nscenario: base.yaml\ncontrollers: [{', '.join(controllers)}]\nsamples: {samples}\nseed: 7\n"
        f"store: {store}\n"
        "draws:\n  plant.links.arm1.3.mass: {uniform: [10, 16]}\n"
    )
    return path


def audited(watch: Path, log: Path, tmp: Path) -> dict[str, str]:
    """The environment of a process audited for what it touches under ``watch`` (tests/support/audit)."""
    tmp.mkdir(parents=True, exist_ok=True)
    python_path = os.pathsep.join(filter(None, [str(AUDIT), os.environ.get("PYTHONPATH")]))
    return {
        **os.environ,
        "PYTHONPATH": python_path,
        "SPACECTL_AUDIT_WATCH": str(watch),
        "SPACECTL_AUDIT_LOG": str(log),
        "TMPDIR": str(tmp),
    }


def touched(log: Path) -> list[dict[str, str]]:
    return [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []


@dataclass
class Cluster:
    """A scheduler and its workers, each a process of Dask's command line in a folder of its own."""

    address: str
    client: Any = None  # the test's own Dask client, to ask the scheduler
    workers: dict[str, subprocess.Popen] = field(default_factory=dict)
    homes: dict[str, Path] = field(default_factory=dict)  # each worker's working directory

    def running(self) -> dict[str, list[str]]:
        """The call stack of each task the workers' threads are running now, by worker name, innermost frame
        last (Dask's call_stack: the threads themselves, which go on with a task the scheduler has dropped)."""
        names = {addr: info["name"] for addr, info in self.client.scheduler_info()["workers"].items()}
        stacks = self.client.call_stack()
        return {names[addr]: ["".join(frames) for frames in tasks.values()] for addr, tasks in stacks.items() if tasks}

    def processing(self) -> dict[str, int]:
        """How many tasks each worker (by name) is processing now, as the scheduler says."""
        names = {addr: info["name"] for addr, info in self.client.scheduler_info()["workers"].items()}
        return {names[addr]: len(keys) for addr, keys in self.client.processing().items() if addr in names}


def start(args: list[str | Path], cwd: Path, env: dict[str, str], procs: list[subprocess.Popen]) -> subprocess.Popen:
    log = (cwd / "log.txt").open("w")
    proc = subprocess.Popen(list(map(str, args)), cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT)
    procs.append(proc)
    return proc


def wait_for(condition, what: str, *procs: subprocess.Popen) -> None:
    deadline = time.monotonic() + WAIT
    while not condition():
        for proc in procs:
            assert proc.poll() is None, f"{proc.args[:3]} ended (status {proc.returncode}) before {what}"
        assert time.monotonic() < deadline, f"gave up waiting for {what}"
        time.sleep(0.05)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    """``dask scheduler`` and two ``dask worker`` processes (a and b, one thread each, no nanny: a killed
    worker stays dead), audited for the client's folder ``tmp_path/client``; every process killed at the end."""
    distributed = pytest.importorskip("distributed")
    procs: list[subprocess.Popen] = []
    try:
        home = tmp_path / "scheduler"
        home.mkdir()
        env = {**os.environ, "TMPDIR": str(home / "tmp")}
        (home / "tmp").mkdir()
        scheduler = start(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file",
             home / "scheduler.json"], home, env, procs,
        )  # fmt: skip
        wait_for(lambda: (home / "scheduler.json").is_file(), "the scheduler's address", scheduler)
        time.sleep(0.2)  # the file is written in one go, but give it a moment to be complete
        found = Cluster(json.loads((home / "scheduler.json").read_text())["address"])
        for name in ("a", "b"):
            home = tmp_path / f"worker-{name}"
            home.mkdir()
            env = audited(tmp_path / "client", home / "touched.jsonl", home / "tmp")
            found.workers[name] = start(
                [DASK, "worker", found.address, "--name", name, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                 "--local-directory", home / "scratch", "--death-timeout", "60"], home, env, procs,
            )  # fmt: skip
            found.homes[name] = home
        with distributed.Client(found.address, timeout=WAIT) as client:
            client.wait_for_workers(2, timeout=WAIT)
            found.client = client
            yield found
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                proc.kill()
            proc.wait(timeout=60)


def folders(root: Path) -> list[Path]:
    return sorted(p for p in root.glob("s*/*") if is_run_dir(p))


def stored(root: Path) -> int:
    """Runs stored so far: the rows written (a chunk at a time) and, with store: full, the folders."""
    rows = len(sweep_table.frame(root, ["sample"])) if sweep_table.has_table(root) else 0
    return max(rows, len(folders(root)))


def local_runs(cli: Cli, sweep: Path, out: Path) -> pd.DataFrame:
    """The sweep made on the local process pool: its rows, by place."""
    ran = cli.process("sweep", sweep, "--out", out, "--workers", "2", "-q")
    assert ran.exit_code == 0, ran.output
    return rows(out / "mc")


def rows(root: Path) -> pd.DataFrame:
    """The sweep's rows by sample/controller, without what depends on the machine (times)."""
    frame = sweep_table.frame(root)
    frame.index = frame["sample"] + "/" + frame["controller"]
    return frame.drop(columns=[c for c in frame.columns if c.endswith("_time")]).sort_index()


def check_store(root: Path, expected: pd.DataFrame, full: bool) -> None:
    """Every run of the manifest stored once, with the local run's metrics, and nothing else; with ``full``
    a sound folder per run (the time series included), each written once."""
    manifest = read_manifest(root)
    places = {f"{s['id']}/{c}" for s in manifest["samples"] for c in manifest["controllers"]}
    assert len(places) == SAMPLES * len(CONTROLLERS) == len(expected)
    found = rows(root)
    assert list(found.index) == sorted(places)  # each run once
    pd.testing.assert_frame_equal(found, expected)
    runs = {f"{p.parent.name}/{p.name}": p for p in folders(root)}
    assert set(runs) == (places if full else set())
    for path in runs.values():
        assert sorted(os.listdir(path)) == sorted(RUN_FILES)
    run_ids = [json.loads((p / PROVENANCE_FILE).read_text())["run_id"] for p in runs.values()]
    assert len(set(run_ids)) == len(run_ids)
    leftovers = [p for p in root.rglob(".tmp-*")]
    assert not leftovers


def check_workers(cluster: Cluster) -> None:
    """No worker opened a file of the client or wrote anything of the store where it runs."""
    for name, home in cluster.homes.items():
        assert touched(home / "touched.jsonl") == [], name
        written = [p for p in home.rglob("*") if p.name in (*RUN_FILES, MANIFEST) or p.name.startswith(".tmp-")]
        assert written == [], name


def sweep_command(cli: Cli, sweep: Path, cluster: Cluster, *more: str) -> list[str]:
    return [str(cli.script), "sweep", str(sweep), "--out", "out", "--scheduler", cluster.address, "-q", *more]


def test_a_worker_killed_mid_sweep_costs_only_its_task_and_every_run_is_stored_once(
    cli: Cli, tmp_path: Path, cluster: Cluster
) -> None:
    client = tmp_path / "client"
    client.mkdir()
    sweep = client_files(client, "full")  # each run's folder, the time series included, shipped back
    expected = local_runs(cli, sweep, tmp_path / "local")
    log = tmp_path / "client-store.jsonl"
    env = audited(client / "out", log, tmp_path / "client-tmp")
    proc = subprocess.Popen(
        sweep_command(cli, sweep, cluster), cwd=client, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    try:
        root = client / "out" / "mc"
        wait_for(lambda: len(folders(root)) >= 2 and cluster.processing().get("a", 0) > 0, "a run on worker a", proc)
        cluster.workers["a"].send_signal(signal.SIGKILL)
        cluster.workers["a"].wait(timeout=60)
        assert len(folders(root)) < SAMPLES * len(CONTROLLERS)  # killed mid-sweep
        out, err = proc.communicate(timeout=WAIT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, (out, err)
    check_store(root, expected, full=True)
    check_workers(cluster)
    # each run written once, by the client: one temporary folder made per run in the whole sweep
    writes = [e for e in touched(log) if e["event"] == "os.mkdir" and Path(e["path"]).name.startswith(".tmp-")]
    assert len(writes) == SAMPLES * len(CONTROLLERS)


def test_a_client_killed_mid_sweep_is_resumed_on_the_cluster(cli: Cli, tmp_path: Path, cluster: Cluster) -> None:
    client = tmp_path / "client"
    client.mkdir()
    sweep = client_files(client, "metrics", duration=60.0)  # rows alone, written by the client
    expected = local_runs(cli, sweep, tmp_path / "local")
    env = {**os.environ, "TMPDIR": str(tmp_path / "client-tmp")}
    (tmp_path / "client-tmp").mkdir()
    proc = subprocess.Popen(
        sweep_command(cli, sweep, cluster), cwd=client, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    root = client / "out" / "mc"
    try:
        wait_for(lambda: stored(root) >= 1, "a run stored (the first row is written at once)", proc)
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    before = rows(root)
    assert 1 <= len(before) < SAMPLES * len(CONTROLLERS)
    resumed = subprocess.run(
        sweep_command(cli, sweep, cluster, "--resume"), cwd=client, env=env, capture_output=True, text=True,
        timeout=WAIT,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    check_store(root, expected, full=False)
    pd.testing.assert_frame_equal(rows(root).loc[before.index], before)  # the stored runs were kept
    check_workers(cluster)


def simulating(stack: str) -> bool:
    """Whether a task's call stack is a run in its compiled loop (past loading or compiling its law)."""
    return ", in closed_loop\n" in stack and ", in warm_up\n" not in stack


def test_sigterm_stops_the_runs_on_the_workers_between_chunks_and_resume_makes_them(
    cli: Cli, tmp_path: Path, cluster: Cluster
) -> None:
    client = tmp_path / "client"
    client.mkdir()
    # two runs of 100 RK4 steps per control period: about 20 s each on a quiet machine, twice STOPPED
    sweep = client_files(client, "metrics", duration=20.0, samples=2, controllers=("tde_smc",), max_step=1e-5)
    env = {**os.environ, "TMPDIR": str(tmp_path / "client-tmp")}
    (tmp_path / "client-tmp").mkdir()
    proc = subprocess.Popen(
        sweep_command(cli, sweep, cluster, "--grace", "0"), cwd=client, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    root = client / "out" / "mc"
    try:
        wait_for(
            lambda: sorted(w for w, stacks in cluster.running().items() if any(map(simulating, stacks))) == ["a", "b"],
            "a run simulating on each worker",
            proc,
        )
        proc.send_signal(signal.SIGTERM)  # --grace 0: the runs in progress are abandoned at once
        signalled = time.monotonic()
        wait_for(lambda: not cluster.running(), "the workers' tasks to end")
        ended = time.monotonic() - signalled
        _, err = proc.communicate(timeout=WAIT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert ended < STOPPED, f"the workers went on {ended:.1f} s after the SIGTERM"
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("interrupted (SIGTERM): 0 runs stored in this run, 2 not"), err
    assert stored(root) == 0 and not list(root.rglob(".tmp-*"))  # nothing of the stopped runs
    resumed = subprocess.run(
        sweep_command(cli, sweep, cluster, "--resume"), cwd=client, env=env, capture_output=True, text=True,
        timeout=WAIT,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    found = rows(root)
    assert list(found.index) == ["s0000/tde_smc", "s0001/tde_smc"]  # each run once
    assert set(found["status"]) == {"ok"}
    check_workers(cluster)
