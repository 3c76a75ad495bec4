"""Sweeps under faults, through real processes: SIGTERM, a killed pool worker, a killed parent, a scenario
edited while the sweep runs, damaged and deleted runs, a hostile manifest, bad schedulers, a full disk, two
resumes at once."""

from __future__ import annotations

import fcntl
import json
import os
import resource
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from support.cli import Cli
from support.refusals import refused

from spacectl.run.execute import _drive, run_sweep
from spacectl.run.executors import ProcessExecutor, ThreadExecutor, WorkerLost, scheduler_problem
from spacectl.run.expand import load_sweep
from spacectl.run.worker import Outcome
from spacectl.scenario.load import ScenarioSource
from spacectl.sim.result import Status
from spacectl.store.provenance import scenario_digest
from spacectl.store.runs import METRICS_FILE, PROVENANCE_FILE, is_run_dir, read_run
from spacectl.store.sweep import LOCK, MANIFEST, MAX_MANIFEST_BYTES, read_manifest, store_state, sweep_fingerprint
from spacectl.store.sweep_summary import summary_frame

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"
MASS = "plant.links.arm1.3.mass"
WAIT = 300.0  # s: a generous bound on anything a test waits for (a loaded machine)


def sweep_file(
    tmp_path: Path, samples: int, duration: float, controllers: str = "[tde_smc]", extra: str = "",
    max_step: float = 1e-3,
) -> Path:  # fmt: skip
    """A sweep of ``samples`` draws of Case C's link mass, each run ``duration`` seconds of simulated time in
    RK4 steps of ``max_step`` (Case C's 1 ms; 1e-5: a hundred steps per control period, a run a hundred times
    as long)."""
    (tmp_path / "base.yaml").write_text(
        f"name: short\nextends: {PAPER / 'case_c.yaml'}\n"
        f"simulation: {{duration: {duration}, max_step: {max_step:.1e}}}\ntrajectory: {{duration: {duration}}}\n"
    )
    path = tmp_path / "tiny.yaml"
    path.write_text(
        f"name: tiny\nscenario: base.yaml\ncontrollers: {controllers}\nsamples: {samples}\nseed: 3\n"
        f"draws:\n  {MASS}: {{uniform: [10, 16]}}\n{extra}"
    )
    return path


def stored(root: Path) -> list[str]:
    """``sample/controller`` of each run the store holds: a row of its dataset, or a run folder."""
    if not (root / MANIFEST).is_file():
        return []
    return sorted(f"{s}/{c}" for s, c in store_state(root, read_manifest(root)).stored)


def folders(root: Path) -> list[Path]:
    return sorted(p for p in root.glob("s*/*") if is_run_dir(p))


def wait_for(condition, proc: subprocess.Popen | None = None, what: str = "") -> None:
    deadline = time.monotonic() + WAIT
    while not condition():
        assert proc is None or proc.poll() is None, f"the sweep ended before {what}: {proc.communicate()}"
        assert time.monotonic() < deadline, f"gave up waiting for {what}"
        time.sleep(0.02)


def descendants(pid: int) -> dict[int, str]:
    """Every process below ``pid`` (from /proc): pid -> command line."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parents[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    found, todo = {}, [pid]
    while todo:
        parent = todo.pop()
        for child, ppid in parents.items():
            if ppid == parent and child not in found:
                try:
                    found[child] = (Path("/proc") / str(child) / "cmdline").read_text().replace("\0", " ")
                except OSError:
                    found[child] = ""
                todo.append(child)
    return found


def running(pid: int) -> bool:
    """Whether ``pid`` is a process that has not exited (a zombie has)."""
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def workers_of(pid: int) -> list[int]:
    """The pool workers of a spacectl process: the forkserver's children."""
    tree = descendants(pid)
    servers = [p for p, cmd in tree.items() if "forkserver" in cmd and p in descendants(pid)]
    return sorted(w for server in servers for w in descendants(server))


def cpu_ticks(pid: int) -> int:
    """The CPU time a process has used so far (user + system, clock ticks; from /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])


def busy_worker(pid: int) -> int:
    """A pool worker of ``pid`` that is running a job now: one whose CPU time grows."""
    while True:
        before = {w: cpu_ticks(w) for w in workers_of(pid)}
        time.sleep(0.2)
        busy = [w for w, ticks in before.items() if cpu_ticks(w) > ticks]
        if busy:
            return busy[0]


def close(proc: subprocess.Popen) -> tuple[str, str]:
    try:
        return proc.communicate(timeout=WAIT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


# -- signals and dead processes --------------------------------------------------------------------------


@pytest.mark.slow
def test_sigterm_finishes_the_runs_in_progress_writes_the_summary_and_leaves_no_process(
    cli: Cli, tmp_path: Path
) -> None:
    path = sweep_file(tmp_path, samples=12, duration=15.0)  # runs of seconds
    out, root = tmp_path / "out", tmp_path / "out" / "tiny"
    proc = cli.popen("sweep", path, "--out", out, "--workers", "2", "-q")
    wait_for(lambda: len(stored(root)) >= 1 and len(workers_of(proc.pid)) == 2, proc, "a run and two busy workers")
    tree = descendants(proc.pid)
    at_signal = len(stored(root))
    proc.send_signal(signal.SIGTERM)
    _, stderr = close(proc)
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr
    assert "SIGTERM: no new run starts" in stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("interrupted (SIGTERM):") and f"spacectl sweep {path} --out {out} --resume" in last, last
    assert [p for p in tree if running(p)] == [], {p: tree[p] for p in tree if running(p)}  # forkserver, workers
    after = stored(root)
    assert at_signal < len(after) < 12  # the runs in progress finished; the rest never started
    assert folders(root) == []  # store: metrics: the rows alone, the last chunk written on the way out
    frame = summary_frame(root)
    assert len(frame) == 12
    assert (frame["status"] == "ok").sum() == len(after) and (frame["status"] == "missing").sum() == 12 - len(after)
    assert not list(root.rglob(".tmp-*"))
    resumed = cli("sweep", path, "--out", out, "--resume", "-q")
    assert resumed.exit_code == 0, resumed.output
    assert len(stored(root)) == 12


@pytest.mark.slow
def test_a_second_signal_abandons_the_runs_in_progress_and_stores_nothing_of_them(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, samples=4, duration=60.0)  # runs of several seconds
    out, root = tmp_path / "out", tmp_path / "out" / "tiny"
    proc = cli.popen("sweep", path, "--out", out, "--workers", "2", "-q")
    wait_for(lambda: len(workers_of(proc.pid)) == 2, proc, "two workers")
    tree = descendants(proc.pid)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    _, stderr = close(proc)
    assert proc.returncode == 130, stderr  # the first signal decides
    assert "SIGTERM again: abandoning the runs in progress" in stderr and "Traceback" not in stderr
    assert stderr.strip().splitlines()[-1].startswith("interrupted (SIGINT): 0 runs stored in this run, 4 not")
    assert [p for p in tree if running(p)] == []
    assert stored(root) == [] and not list(root.rglob(".tmp-*"))
    assert set(summary_frame(root)["status"]) == {"missing"}


@pytest.mark.slow
def test_grace_is_how_long_the_runs_in_progress_may_go_on_then_they_are_abandoned_and_resume_completes(
    cli: Cli, tmp_path: Path
) -> None:
    path = sweep_file(tmp_path, samples=4, duration=60.0)  # runs of several seconds, far more than the grace
    out, root = tmp_path / "out", tmp_path / "out" / "tiny"
    proc = cli.popen("sweep", path, "--out", out, "--workers", "2", "-q", "--grace", "0.5")
    wait_for(lambda: len(workers_of(proc.pid)) == 2, proc, "two workers")
    busy_worker(proc.pid)  # a run in progress: a worker computing
    tree = descendants(proc.pid)
    at_signal = stored(root)
    proc.send_signal(signal.SIGTERM)  # one signal: only the grace abandons the runs in progress
    _, stderr = close(proc)
    assert proc.returncode == 143, stderr
    assert "SIGTERM: no new run starts; the runs in progress finish (at most 0.5 s)" in stderr
    assert "SIGTERM again" not in stderr and "Traceback" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith(f"interrupted (SIGTERM): 0 runs stored in this run, {4 - len(at_signal)} not"), last
    assert [p for p in tree if running(p)] == [], {p: tree[p] for p in tree if running(p)}
    assert stored(root) == at_signal and not list(root.rglob(".tmp-*"))  # nothing of the abandoned runs
    frame = summary_frame(root)
    assert len(frame) == 4 and (frame["status"] == "missing").sum() == 4 - len(at_signal)
    resumed = cli("sweep", path, "--out", out, "--resume", "-q")
    assert resumed.exit_code == 0, resumed.output
    assert len(stored(root)) == 4 and set(summary_frame(root)["status"]) == {"ok"}


@pytest.mark.slow
def test_a_killed_worker_costs_its_run_only_which_is_made_again(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, samples=6, duration=60.0)  # runs of a second or more, even on an idle machine
    out, root = tmp_path / "out", tmp_path / "out" / "tiny"
    proc = cli.popen("sweep", path, "--out", out, "--workers", "2", "-q")
    wait_for(lambda: len(stored(root)) >= 1 and len(workers_of(proc.pid)) == 2, proc, "two workers")
    victim = busy_worker(proc.pid)  # four runs left: both workers have one; kill one that is computing
    os.kill(victim, signal.SIGKILL)
    _, stderr = close(proc)
    assert proc.returncode == 0, stderr  # the lost run made again, the other worker's run kept
    retried = [line for line in stderr.splitlines() if line.startswith("retrying ")]
    assert len(retried) == 1 and f"pid {victim}" in retried[0] and "SIGKILL" in retried[0], stderr
    assert "BrokenProcessPool" not in stderr and "error" not in stderr
    assert len(stored(root)) == 6
    assert set(summary_frame(root)["status"]) == {"ok"}


@pytest.mark.slow
def test_workers_do_not_outlive_a_parent_killed_by_sigkill(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, samples=8, duration=20.0)
    out = tmp_path / "out"
    proc = cli.popen("sweep", path, "--out", out, "--workers", "2", "-q")
    wait_for(lambda: len(workers_of(proc.pid)) == 2, proc, "two workers")
    tree = descendants(proc.pid)
    proc.kill()  # the parent alone: its workers see it go
    close(proc)
    wait_for(lambda: not any(running(p) for p in tree), what="the workers to exit")
    written = stored(out / "tiny")
    time.sleep(5.0)  # longer than a run: a worker left over would store another
    assert stored(out / "tiny") == written


def _suicide(n: int) -> int:
    if n == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.5)
    return n


def test_the_process_pool_fails_the_dead_workers_job_alone() -> None:
    with ProcessExecutor(2) as pool:
        futures = [pool.submit(_suicide, n) for n in range(4)]
        results = []
        for future in futures:
            try:
                results.append(future.result(timeout=WAIT))
            except WorkerLost as exc:
                results.append(str(exc))
    assert results[0] == 0 and results[2:] == [2, 3]
    assert "died (killed by SIGKILL)" in results[1]


@dataclass(frozen=True)
class _Job:
    name: str
    controller: str = "c"


def _die_for(job: _Job) -> Outcome:
    if job.name == "doomed":
        os.kill(os.getpid(), signal.SIGKILL)
    return Outcome(job.name, job.controller, Status.OK)


def test_a_run_whose_worker_dies_twice_fails_with_the_reason_and_the_others_are_made() -> None:
    jobs = [_Job("a"), _Job("doomed"), _Job("b"), _Job("c")]
    retried: list[str] = []
    with ProcessExecutor(2) as pool:
        outcomes = _drive(pool, _die_for, jobs, None, lambda _o: None, lambda job, why: retried.append(job.name))
    assert [(o.name, o.status) for o in outcomes] == [("a", "ok"), ("doomed", "error"), ("b", "ok"), ("c", "ok")]
    assert retried == ["doomed"]
    assert "died (killed by SIGKILL), on each of 2 tries" in outcomes[1].error


# -- the documents the sweep checked -----------------------------------------------------------------------


@pytest.mark.slow
def test_the_runs_are_of_the_scenario_as_checked_not_as_edited_while_the_sweep_runs(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, samples=4, duration=0.5)
    sweep, _ = load_sweep(path)
    source = ScenarioSource(tmp_path / "base.yaml")
    expected = {s.id: scenario_digest(source.load(sweep.overrides(s)).document) for s in sweep.samples}
    out, root = tmp_path / "out", tmp_path / "out" / "tiny"
    proc = cli.popen("sweep", path, "--out", out, "--workers", "2", "-q", "--keep", "s0000,s0003")
    wait_for(lambda: (root / MANIFEST).is_file(), proc, "the manifest")  # checked; no worker has started
    base = tmp_path / "base.yaml"
    base.write_text(base.read_text().replace("duration: 0.5}", "duration: 0.25}"))  # both durations
    _, stderr = close(proc)
    assert proc.returncode == 0, stderr
    man = read_manifest(root)
    assert man["scenario_sha256"] == scenario_digest(sweep.document)
    kept = folders(root)
    assert [p.parent.name for p in kept] == ["s0000", "s0003"]  # --keep
    for run in map(read_run, kept):
        assert run.provenance["scenario_sha256"] == expected[run.scenario]
        assert run.scenario_document()["simulation"]["duration"] == 0.5
        assert run.provenance["sweep"]["fingerprint"] == man["fingerprint"]
    samples = summary_frame(root, columns=["samples"])["samples"]
    assert samples.nunique() == 1 and samples.iloc[0] == read_run(kept[0]).metrics["samples"]  # 0.5 s, every run
    refused = cli("sweep", path, "--out", out, "--resume", "-q")
    assert refused.exit_code == 2 and "changed since the sweep was started" in refused.stderr


# -- damaged runs, a hostile manifest ------------------------------------------------------------------


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished sweep of three samples, their run folders kept (``store: full``), in a folder of its own,
    copied by each test."""
    folder = tmp_path_factory.mktemp("made")
    sweep, _ = load_sweep(sweep_file(folder, samples=3, duration=0.05, extra="store: full\n"))
    with ThreadExecutor(1) as executor:
        run_sweep(sweep, folder / "out", executor, command=["test"])
    return folder


@pytest.fixture
def store(made: Path, tmp_path: Path) -> tuple[Path, Path]:
    """(the sweep file, the sweep's store) in a copy of :func:`made`."""
    shutil.copytree(made, tmp_path, dirs_exist_ok=True)
    return tmp_path / "tiny.yaml", tmp_path / "out" / "tiny"


def test_resume_makes_damaged_runs_again_and_names_them(cli: Cli, store: tuple[Path, Path]) -> None:
    path, root = store
    (root / "s0000" / "tde_smc" / METRICS_FILE).write_text("{")  # damaged
    (root / "s0001" / "tde_smc" / PROVENANCE_FILE).unlink()  # a file of it deleted
    shutil.rmtree(root / "s0002" / "tde_smc")  # deleted whole
    result = cli("sweep", path, "--out", root.parent, "--resume", "-q")
    assert result.exit_code == 0, result.output
    lines = result.stderr.splitlines()
    assert lines[0] == "making 2 damaged runs again:", result.stderr
    assert lines[1].startswith("  s0000/tde_smc: ") and "metrics.json:1:2: invalid JSON" in lines[1], lines
    assert lines[2].startswith("  s0001/tde_smc: ") and "provenance.json: missing" in lines[2], lines
    assert "force" not in result.output
    assert len(folders(root)) == 3
    assert set(summary_frame(root)["status"]) == {"ok"}


def test_a_run_of_other_values_than_the_manifests_is_corrupt_and_made_again(cli: Cli, store: tuple[Path, Path]) -> None:
    path, root = store
    prov_file = root / "s0001" / "tde_smc" / PROVENANCE_FILE
    prov = json.loads(prov_file.read_text())
    prov["sweep"]["values"][MASS] = 99.0
    prov_file.write_text(json.dumps(prov))
    report = cli("report", root, "-o", root.parent / "r.md")  # a broken run is named, never shown as numbers
    assert report.exit_code == 2 and "s0001/tde_smc/provenance.json: sweep.values disagree" in report.stderr
    row = summary_frame(root).set_index("sample").loc["s0001"]
    assert row["status"] == "corrupt" and "sweep.values disagree with sweep.json" in row["error"]
    result = cli("sweep", path, "--out", root.parent, "--resume", "-q")
    assert result.exit_code == 0 and "s0001/tde_smc" in result.stderr, result.output
    assert read_run(root / "s0001" / "tde_smc").provenance["sweep"]["values"][MASS] != 99.0


def _tampered(root: Path) -> str:
    man = json.loads((root / MANIFEST).read_text())
    man["samples"][1]["values"][MASS] = 99.0
    return json.dumps(man, indent=2)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("[]", ":1:1: <root>: must be a mapping"),
        ("{}", ":1:1: <root>: not a sweep manifest"),
        ('{"format": 1, "name": ', ":1:23: <root>: invalid JSON: Expecting value"),
        ('{"format": NaN}', ":1:1: <root>: invalid JSON: NaN is not a JSON number"),
        (_tampered, ": fingerprint: does not match what it covers"),
    ],
)
def test_a_bad_manifest_is_one_located_line_and_exit_2(cli: Cli, store: tuple[Path, Path], text, expected: str) -> None:
    path, root = store
    (root / MANIFEST).write_text(text(root) if callable(text) else text)
    for args in (("sweep", path, "--out", root.parent, "--resume"), ("report", root, "-o", root.parent / "r.html")):
        result = cli(*args)
        assert result.exit_code == 2, result.output
        first = result.stderr.splitlines()[0]
        assert first.startswith(f"{root / MANIFEST}:") and expected in first, result.stderr
        assert "Traceback" not in result.output
    assert not (root.parent / "r.html").exists()


def test_a_huge_manifest_is_refused_unread(cli: Cli, store: tuple[Path, Path]) -> None:
    path, root = store
    with (root / MANIFEST).open("r+b") as fh:
        fh.truncate(100 << 20)  # sparse: 100 MB that were never written
    problem = refused(cli("sweep", path, "--out", root.parent, "--resume"), root / MANIFEST)
    assert (problem.place, problem.field) == ("1:1", "<root>"), problem
    assert problem.message.startswith("104857600 bytes, more than the"), problem
    assert MAX_MANIFEST_BYTES < 100 << 20


def test_a_manifest_tampered_with_its_fingerprint_made_again_is_caught_by_the_runs(
    cli: Cli, store: tuple[Path, Path]
) -> None:
    path, root = store
    man = json.loads((root / MANIFEST).read_text())
    man["samples"][1]["values"][MASS] = 99.0
    args = (man["sweep_sha256"], man["scenario_sha256"], man["robot_sha256"], man["controllers"], man["samples"])
    man["fingerprint"] = sweep_fingerprint(*args)
    (root / MANIFEST).write_text(json.dumps(man, indent=2))
    frame = summary_frame(root)
    assert set(frame["status"]) == {"corrupt"}  # every run names the fingerprint it was made under
    assert all("sweep.fingerprint" in e for e in frame["error"])
    refused = cli("sweep", path, "--out", root.parent, "--resume")
    assert refused.exit_code == 2 and "cannot resume" in refused.stderr  # the sweep file says otherwise


# -- schedulers, a full disk, two sweeps of one store ---------------------------------------------------


@pytest.mark.parametrize("address", ["foo", "ucx://x", "inproc://x", "tcp://host", "tcp://host:99999", ""])
def test_a_bad_scheduler_is_refused_before_anything_is_written(cli: Cli, tmp_path: Path, address: str) -> None:
    path = sweep_file(tmp_path, samples=2, duration=0.05)
    result = cli("sweep", path, "--out", tmp_path / "out", "--scheduler", address)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"error: --scheduler {address}: "), result.stderr
    assert not (tmp_path / "out").exists()
    assert scheduler_problem(address) is not None


def test_scheduler_addresses_that_are_taken() -> None:
    assert [scheduler_problem(a) for a in ("local", "tcp://127.0.0.1:8786", "tcp://head-node.lan:8786")] == [None] * 3
    assert scheduler_problem("tcp://[::1]:8786") is None


@pytest.mark.slow
def test_an_unreachable_scheduler_is_refused_before_anything_is_written(cli: Cli, tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    path = sweep_file(tmp_path, samples=2, duration=0.05)
    result = cli.process("sweep", path, "--out", tmp_path / "out", "--scheduler", "tcp://127.0.0.1:9")
    assert result.exit_code == 2, result.output
    assert "error: --scheduler tcp://127.0.0.1:9: no Dask scheduler answered within 5 s" in result.stderr
    assert not (tmp_path / "out").exists()


def _small_files() -> None:
    """In the child: files may not grow past 2 kB (what a full disk does to a write), failing with EFBIG."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))


@pytest.mark.slow
def test_a_manifest_that_cannot_be_written_leaves_nothing_that_blocks_a_rerun(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, samples=40, duration=0.05)  # a manifest of about 5 kB
    out = tmp_path / "out"
    done = subprocess.run(
        [cli.script, "sweep", path, "--out", out, "-q"], capture_output=True, text=True, preexec_fn=_small_files
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"error: {out / 'tiny'}: cannot write the sweep's manifest"), done.stderr
    assert "Traceback" not in done.stderr
    assert not (out / "tiny").exists()
    again = cli.process("sweep", path, "--out", out, "-q")
    assert again.exit_code == 0, again.output
    assert len(stored(out / "tiny")) == 40


@pytest.mark.slow
def test_a_second_sweep_of_a_running_store_is_refused_at_once_and_the_lock_dies_with_its_holder(
    cli: Cli, tmp_path: Path
) -> None:
    path = sweep_file(tmp_path, samples=2, duration=60.0, max_step=1e-5)  # about a minute a run: it outlasts the test
    out, root = tmp_path / "out", tmp_path / "out" / "tiny"
    first = cli.popen("sweep", path, "--out", out, "--workers", "1", "-q", start_new_session=True)
    try:
        # the lock's evidence: its holder writes its pid there once the flock is taken, and keeps it to the end
        wait_for(
            lambda: (root / LOCK).is_file() and (root / LOCK).read_text().strip() == str(first.pid), first, "the lock"
        )
        second = cli.process("sweep", path, "--out", out, "--resume", "-q")
        assert second.exit_code == 2, second.output
        expected = f"error: {root} is being run by another spacectl sweep (pid {first.pid}): wait for it to end"
        assert second.stderr.startswith(expected), second.stderr
        assert first.poll() is None
    finally:
        os.killpg(first.pid, signal.SIGKILL)  # the lock goes with its holder (and the minutes of runs it had left)
        close(first)
    assert (root / LOCK).exists()  # the file stays, and blocks nobody: the next sweep takes its flock at once
    fd = os.open(root / LOCK, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        os.close(fd)


def _namespaced(script: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``sh -c script`` in a user and mount namespace of its own (a tmpfs it mounts is gone with it)."""
    if shutil.which("unshare") is None:
        pytest.skip("no unshare")
    probe = subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip("user namespaces are not available here")
    argv = ["unshare", "--user", "--map-root-user", "--mount", "sh", "-c", script]
    return subprocess.run(argv, capture_output=True, text=True, cwd=cwd, timeout=WAIT)


@pytest.mark.slow
def test_a_full_disk_then_a_read_only_one(cli: Cli, tmp_path: Path) -> None:
    """On a real tmpfs: full while sweep.json is written (exit 2, nothing kept, the same folder takes the sweep
    once there is room), then read-only for --resume (exit 2 before anything runs)."""
    sweep_file(tmp_path, samples=3, duration=0.05)
    (tmp_path / "disk").mkdir()
    spacectl = f"{cli.script} sweep tiny.yaml -o disk/out -q"
    done = _namespaced(
        f"mount -t tmpfs -o size=8k tmpfs disk && {spacectl}; echo rc=$?; ls -A disk/out; "
        f"mount -o remount,size=4m disk && {spacectl}; echo rc=$?; ls disk/out/tiny | wc -l; "
        f"rm -r disk/out/tiny/results && mount -o remount,ro disk && {spacectl} --resume; echo rc=$?",
        tmp_path,
    )
    lines = (done.stdout + done.stderr).splitlines()
    assert "error: disk/out/tiny: cannot write the sweep's manifest (the disk is full); nothing of it was kept" in lines
    full, roomy, read_only = (i for i, line in enumerate(lines) if line.startswith("rc="))
    assert lines[full] == "rc=2" and lines[full + 1] == "rc=0", lines  # nothing left in disk/out to block the rerun
    assert lines[roomy] == "rc=0" and int(lines[roomy + 1]) >= 5, lines  # results/, sweep.json, sweep.yaml, ...
    assert lines[read_only] == "rc=2" and "error: --out disk/out: disk/out is not writable" in lines, lines
    assert "Traceback" not in done.stderr
