"""Runs made where the store is not: a shipped job (a Dask worker's) writes nothing and needs none of the
client's files, its outcome carries the run's files, and the client writes them with the local path's own
writer; a worker of another spacectl version refuses the job in one line."""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import shutil
import time
from pathlib import Path

import pytest

from spacectl import _version
from spacectl.run.expand import load_sweep
from spacectl.run.plan import plan_sweep
from spacectl.run.worker import Job, ScenarioRecipe, land, make_remote_run, make_run
from spacectl.sim.result import Status
from spacectl.store.runs import METRICS_FILE, PROVENANCE_FILE, RUN_ID, SCENARIO_FILE, load_run
from spacectl.store.sweep import StoreState

REPO = Path(__file__).resolve().parents[1]


def client_sweep(folder: Path, store: str = "full") -> Path:
    """A sweep over a robot composed of vendored URDF files (a UR5 and a Panda), every file in ``folder``."""
    shutil.copytree(REPO / "scenarios" / "studies", folder / "studies")
    shutil.copytree(REPO / "scenarios" / "robots", folder / "robots")
    base = "name: short\nextends: studies/servicer_capture.yaml\nsimulation: {duration: 0.02}\n"
    (folder / "base.yaml").write_text(base)
    path = folder / "grasp.yaml"
    path.write_text(
        f"name: grasp\nscenario: base.yaml\ncontrollers: [ctc]\nstore: {store}\n"
        "grid:\n  payload.ur5.plant.mass: [1.0, 3.0]\n"
    )
    return path


def jobs(tmp_path: Path) -> list[Job]:
    client = tmp_path / "client"
    client.mkdir()
    sweep, _ = load_sweep(client_sweep(client))
    (tmp_path / "local" / "grasp").mkdir(parents=True)
    return plan_sweep(sweep, tmp_path / "local" / "grasp", state=StoreState()).jobs


def shipped(job: Job, root: Path) -> Job:
    """``job`` as a Dask worker gets it (its document parsed afresh: a process that has not seen it)."""
    recipe = dataclasses.replace(job.scenario, key=f"{job.scenario.key}-elsewhere")
    return dataclasses.replace(job, scenario=recipe, root=os.fspath(root), ship=True, version=_version.__version__)


def test_a_shipped_run_needs_no_client_file_writes_nothing_and_lands_as_the_local_run(tmp_path: Path) -> None:
    made = jobs(tmp_path)
    local = [make_run(job) for job in made]
    assert [o.status for o in local] == [Status.OK, Status.OK]
    client = tmp_path / "client"
    client.rename(tmp_path / "gone")  # the scenario, the robot and its URDF files are no longer there
    remote = tmp_path / "remote" / "grasp"
    outcomes = [make_remote_run(shipped(job, remote)) for job in made]
    assert not (tmp_path / "remote").exists() and not client.exists()  # nothing written on the worker
    for outcome in outcomes:
        assert outcome.status == Status.OK and outcome.path is None, outcome.error
        assert set(outcome.files.files) == {METRICS_FILE, SCENARIO_FILE, PROVENANCE_FILE}
        assert isinstance(pickle.loads(pickle.dumps(outcome)).files.series, bytes)  # as Dask sends it: Parquet
    outcomes = [pickle.loads(pickle.dumps(outcome)) for outcome in outcomes]  # back from the worker
    landed = [land(shipped(job, remote), outcome) for job, outcome in zip(made, outcomes, strict=True)]
    for mine, theirs in zip(local, landed, strict=True):
        assert theirs.files is None and theirs.path == os.fspath(remote / mine.name / "ctc")
        assert theirs.metrics == mine.metrics
        a, b = Path(mine.path), Path(theirs.path)
        for name in (METRICS_FILE, SCENARIO_FILE):
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
        first, second = load_run(a), load_run(b)  # the time series read back, checked against its write's stamp
        assert (first.to_frame() == second.to_frame()).all().all()
        stamps = [json.loads((p / PROVENANCE_FILE).read_text())[RUN_ID] for p in (a, b)]
        assert stamps[0] != stamps[1]


def test_a_sweep_over_robot_files_reads_them_on_the_client(tmp_path: Path) -> None:
    """A grid axis over ``robot:`` names files: the plan inlines each sample's robot, so the worker opens none,
    and the run is the one the file gives."""
    client = tmp_path / "client"
    shutil.copytree(REPO / "scenarios" / "paper", client / "paper")
    shutil.copytree(REPO / "scenarios" / "robots", client / "robots")
    heavy = (client / "robots" / "paper_dual_arm.yaml").read_text().replace("mass: 400.0", "mass: 800.0", 1)
    assert heavy != (client / "robots" / "paper_dual_arm.yaml").read_text()
    (client / "robots" / "heavy.yaml").write_text(heavy)
    (client / "base.yaml").write_text("name: short\nextends: paper/case_a.yaml\nsimulation: {duration: 0.02}\n")
    path = client / "robots.yaml"
    path.write_text("name: robots\nscenario: base.yaml\ncontrollers: [ctc]\ngrid:\n  robot: [robots/heavy.yaml]\n")
    sweep, _ = load_sweep(path)
    (job,) = plan_sweep(sweep, tmp_path / "store" / "robots", state=StoreState()).jobs
    from_file = ScenarioRecipe(job.scenario.text, tuple(sweep.overrides(sweep.samples[0])), "from-file").load()
    assert isinstance(job.scenario.overrides[0].value, dict)  # the robot inline
    assert job.scenario.robot_file == os.fspath(client / "robots" / "heavy.yaml")
    client.rename(tmp_path / "gone")
    outcome = make_remote_run(shipped(job, tmp_path / "store" / "robots"))
    assert outcome.status == Status.OK, outcome.error
    assert job.scenario.load().document == from_file.document
    assert from_file.document["robot"]["base"]["mass"] == 800.0


def test_landing_keeps_the_store_contract_a_stored_run_is_not_replaced_unless_forced(tmp_path: Path) -> None:
    job = dataclasses.replace(jobs(tmp_path)[0], force=False)
    outcome = make_remote_run(shipped(job, tmp_path / "store"))
    first = land(shipped(job, tmp_path / "store"), outcome)
    again = land(shipped(job, tmp_path / "store"), outcome)
    assert first.status == Status.OK and again.status == Status.EXISTS
    assert again.error == f"{first.path} exists, use --force" and again.files is None and again.metrics is None
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the store should be\n")
    failed = land(shipped(job, blocked), outcome)
    assert failed.status == Status.ERROR and failed.error.startswith("not stored: ") and "\n" not in failed.error


def test_a_worker_of_another_version_fails_the_run_saying_both(tmp_path: Path) -> None:
    job = dataclasses.replace(jobs(tmp_path)[0], version="0.0.1", ship=True)
    outcome = make_remote_run(job)
    assert outcome.status == Status.ERROR and outcome.files is None and outcome.metrics is None
    mine = _version.__version__
    said = f"this worker runs spacectl {mine}, the client 0.0.1: install spacectl==0.0.1 on the workers"
    assert outcome.error == said


@pytest.mark.slow
def test_a_dask_worker_of_another_version_fails_every_run_in_one_line(tmp_path: Path) -> None:
    """Through real processes: a LocalCluster whose workers report another version (set before any job)."""
    distributed = pytest.importorskip("distributed")
    from spacectl.run.execute import run_sweep
    from spacectl.run.executors import DaskExecutor

    client = tmp_path / "client"
    client.mkdir()
    sweep, _ = load_sweep(client_sweep(client, store="metrics"))

    def other_version() -> None:
        import spacectl._version

        spacectl._version.__version__ = "0.0.1"

    with (
        distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        DaskExecutor(cluster) as executor,
    ):
        executor.client.run(other_version)
        result = run_sweep(sweep, tmp_path / "out", executor)
    assert [o.status for o in result.outcomes] == [Status.ERROR, Status.ERROR]
    why = f"this worker runs spacectl 0.0.1, the client {_version.__version__}: install spacectl=="
    assert all(o.error.startswith(why) for o in result.outcomes)
    assert not list((tmp_path / "out" / "grasp").glob("s*/ctc"))


@pytest.mark.slow
def test_the_dask_executor_gives_jobs_to_workers_that_join_later() -> None:
    """A cluster that grows (a batch queue starting its jobs, an adaptive cluster): the executor counts again."""
    distributed = pytest.importorskip("distributed")
    from spacectl.run.executors import RECOUNT, DaskExecutor

    with (
        distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        DaskExecutor(cluster) as executor,
    ):
        assert executor.workers == 1
        cluster.scale(3)
        executor.client.wait_for_workers(3, timeout=300)
        deadline = time.monotonic() + 300
        while executor.workers != 3:
            assert time.monotonic() < deadline, "the executor never counted the new workers"
            time.sleep(RECOUNT / 4)
