"""Sweeps: expansion, located errors, seeding, the store and its summary, resume after a kill, Dask = local pool."""

from __future__ import annotations

import json
import os
import shutil
import signal
import time
from pathlib import Path

import pandas as pd
import pytest
from support.cli import Cli
from support.fake_runs import dead_pid
from support.refusals import refused

from spacectl.files.errors import SpacectlFileError
from spacectl.run.execute import run_sweep
from spacectl.run.executors import DaskExecutor, ProcessExecutor, ThreadExecutor
from spacectl.run.expand import load_sweep
from spacectl.run.simulation import simulate
from spacectl.scenario.load import load_scenario
from spacectl.sim.metrics import metrics
from spacectl.store import sweep_table
from spacectl.store.runs import METRICS_FILE, TIMESERIES_FILE, is_run_dir, read_timeseries, tmp_prefix
from spacectl.store.sweep import MANIFEST, read_manifest
from spacectl.store.sweep_summary import SWEPT, summary_frame
from spacectl.store.sweep_table import read_table

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"


def base(tmp_path: Path, duration: float = 0.2, case: str = "case_c") -> Path:
    """The paper's case, shortened: a few hundred control steps per run."""
    path = tmp_path / "base.yaml"
    path.write_text(
        f"name: short\nextends: {PAPER / (case + '.yaml')}\n"
        f"simulation: {{duration: {duration}}}\ntrajectory: {{duration: {duration}}}\n"
    )
    return path


def sweep_file(tmp_path: Path, body: str, name: str = "tiny", duration: float = 0.2, case: str = "case_c") -> Path:
    base(tmp_path, duration, case)
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"name: {name}\nscenario: base.yaml\n{body}")
    return path


MASS = "plant.links.arm1.3.mass"
GRID_AND_DRAWS = f"""controllers: [ctc_smc, tde_smc]
grid:
  controllers.tde_smc.period: [0.001, 0.002]
  controllers.tde_smc.lambda: [4.0, 5.0, 6.0]
samples: 4
seed: 11
draws:
  {MASS}: {{uniform: [10.0, 16.0]}}
  plant.links.arm2.3.mass: {{normal: [13.0, 0.5]}}
"""


# -- expansion and checks -------------------------------------------------------------------------------


def test_grid_axes_form_their_product_each_with_the_draws(tmp_path: Path) -> None:
    sweep, _ = load_sweep(sweep_file(tmp_path, GRID_AND_DRAWS))
    assert len(sweep.samples) == 2 * 3 * 4
    assert [s.id for s in sweep.samples[:3]] == ["s0000", "s0001", "s0002"]
    grid = [(s.values["controllers.tde_smc.period"], s.values["controllers.tde_smc.lambda"]) for s in sweep.samples]
    assert grid[::4] == [(0.001, 4.0), (0.001, 5.0), (0.001, 6.0), (0.002, 4.0), (0.002, 5.0), (0.002, 6.0)]
    draws = [s.values[MASS] for s in sweep.samples]
    assert all(10.0 <= m <= 16.0 for m in draws)
    assert len(set(draws[:4])) == 4
    assert draws[:4] * 6 == draws  # every grid point gets the same draws (common random numbers)
    assert sweep.controllers == ("ctc_smc", "tde_smc")
    assert sweep.dropped == ("ctc",)


def test_the_same_sweep_gives_the_same_draws_and_another_seed_others(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, GRID_AND_DRAWS)
    first, _ = load_sweep(path)
    again, _ = load_sweep(path)
    assert [s.values for s in first.samples] == [s.values for s in again.samples]
    assert first.fingerprint() == again.fingerprint()
    path.write_text(path.read_text().replace("seed: 11", "seed: 12"))
    other, _ = load_sweep(path)
    assert [s.values[MASS] for s in other.samples] != [s.values[MASS] for s in first.samples]
    assert other.fingerprint() != first.fingerprint()
    path.write_text(path.read_text().replace("seed: 12", "seed: 11").replace("  plant.links.arm2.3.mass", "  # x"))
    fewer, _ = load_sweep(path)  # removing an axis leaves the other axes' draws as they were
    assert [s.values[MASS] for s in fewer.samples] == [s.values[MASS] for s in first.samples]


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ("grid:\n  controllers.tde_smc.perod: [0.001]\n", "tiny.yaml:4:31: controllers.tde_smc.perod: unknown field"),
        (
            "grid:\n  plant.lnks.arm1.3.mass: [12.0]\n",
            "tiny.yaml:4:3: grid.plant.lnks.arm1.3.mass: unknown field 'lnks'",
        ),
        ("grid:\n  controllers.tde_smc.period: [0.001, abc]\n", "tiny.yaml:4:39: controllers.tde_smc.period: must be"),
        (
            f"samples: 3\ndraws:\n  {MASS}: {{uniform: [16.0, 10.0]}}\n",
            "tiny.yaml:5:28: draws.plant.links.arm1.3.mass: uniform: [a, b] needs a <= b",
        ),
        (
            f"samples: 3\ndraws:\n  {MASS}: {{beta: [1, 2]}}\n",
            "tiny.yaml:5:29: draws.plant.links.arm1.3.mass.beta: unknown field",
        ),
        (f"samples: 3\ndraws:\n  {MASS}: {{normal: [-10.0, 1.0]}}\n", f"tiny.yaml:5:3: {MASS}: must be greater than 0"),
        (f"draws:\n  {MASS}: {{uniform: [10.0, 16.0]}}\n", "tiny.yaml:4:3: draws: random draws need samples: N"),
        (
            "controllers: [ctc, pid]\ngrid:\n  seed: [1]\n",
            "tiny.yaml:3:20: controllers.1: the scenario has no controller",
        ),
        (
            "controllers: [ctc]\ngrid:\n  controllers.tde_smc.period: [0.001]\n",
            "tiny.yaml:5:3: grid.controllers.tde_smc.period: controller 'tde_smc' is not among the sweep's controllers",
        ),
    ],
)
def test_bad_axes_are_located_in_the_sweep_file_before_anything_runs(
    cli: Cli, tmp_path: Path, body: str, expected: str
) -> None:
    path = sweep_file(tmp_path, body)
    result = cli("sweep", path, "--out", tmp_path / "out")
    assert result.exit_code == 2, result.output
    assert expected in result.stderr.splitlines()[0], result.stderr
    assert result.stderr.splitlines()[0].startswith(str(path))
    assert not (tmp_path / "out").exists()


# -- running, the store, the summary and the report ----------------------------------------------------


@pytest.mark.slow
def test_sweep_store_summary_and_report(cli: Cli, tmp_path: Path) -> None:
    body = "controllers: [ctc, tde_smc]\ngrid:\n  controllers.ctc.period: [0.00025, 0.001]\n"
    path = sweep_file(tmp_path, body, case="case_a")  # the paper's CTC diverges when held for 1 ms
    out = tmp_path / "out"
    result = cli("sweep", path, "--out", out, "--workers", "2")
    assert result.exit_code == 1, result.output  # a run diverged
    root = out / "tiny"
    man = read_manifest(root)
    assert [s["id"] for s in man["samples"]] == ["s0000", "s0001"]
    assert not list(root.glob("s[0-9]*"))  # store: metrics (the default): no run folder, a row per run
    rows = read_table(root).to_pandas()
    assert sorted(zip(rows["sample"], rows["controller"], strict=True)) == [
        ("s0000", "ctc"), ("s0000", "tde_smc"), ("s0001", "ctc"), ("s0001", "tde_smc")]  # fmt: skip
    assert rows["controllers.ctc.period"].tolist() == [0.00025, 0.00025, 0.001, 0.001]  # the swept field, by path
    assert (root / "base_scenario.yaml").is_file() and (root / "sweep_provenance.json").is_file()  # once a sweep
    frame = summary_frame(root)
    assert len(frame) == 4
    status = dict(zip(zip(frame["sample"], frame["controller"], strict=True), frame["status"], strict=True))
    assert status == {("s0000", "ctc"): "ok", ("s0000", "tde_smc"): "ok", ("s0001", "ctc"): "diverged",
                      ("s0001", "tde_smc"): "ok"}  # fmt: skip
    diverged = frame[frame["status"] == "diverged"].iloc[0]
    assert 0.0 < diverged["diverged_at"] < 0.2
    assert pd.isna(diverged["max_rms_error"]) and pd.isna(diverged["rms_error.base_x"])
    assert "diverged at t=" in (root / "summary.md").read_text()
    report = tmp_path / "report.html"
    assert cli("report", root, "-o", report).exit_code == 0
    page = report.read_text()
    # box plots, RMS vs the period, each indicator of a sliding-mode study but input_tv_cmd (no actuators) vs the
    # period, failure rates, inline: nothing external
    assert page.count("<figure") == 3 + len(SWEPT) - 1
    assert page.count("<svg") == 4 + 1 + len(SWEPT) - 1 + 1  # the box plots: a panel per DOF group
    assert "diverged" in page and "src=" not in page and 'href="http' not in page
    assert "No run diverged or failed" not in page
    md = tmp_path / "report.md"
    assert cli("report", root, "-o", md).exit_code == 0
    figures = tmp_path / "report_figures"
    boxes = {f"rms_box_{g}.svg" for g in ("base_position", "base_attitude", "arm1_joints", "arm2_joints")}
    indicators = {f"{name}_vs_0.svg" for name in SWEPT if name != "input_tv_cmd"}
    assert {p.name for p in figures.iterdir()} == {*boxes, "rms_vs_0.svg", *indicators, "failure_rate.svg"}
    assert "](report_figures/rms_box_base_position.svg)" in md.read_text()
    assert ">controllers.ctc.period [s]<" in (figures / "rms_vs_0.svg").read_text()  # the schema's unit
    assert ">RMS error [m]<" in (figures / "rms_box_base_position.svg").read_text()


@pytest.mark.slow
def test_store_full_keeps_every_nth_sample(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, "controllers: [tde_smc]\nstore: full\ntimeseries_every: 10\ngrid:\n  seed: [0]\n")
    path.write_text(path.read_text().replace("  seed: [0]", "  controllers.tde_smc.period: [0.001]"))
    sweep, _ = load_sweep(path)
    with ThreadExecutor(1) as executor:
        result = run_sweep(sweep, tmp_path / "out", executor, command=["test"])
    series = read_timeseries(result.root / "s0000" / "tde_smc")
    samples = json.loads((result.root / "s0000" / "tde_smc" / METRICS_FILE).read_text())["samples"]
    assert len(series) == -(-samples // 10)
    assert series["t"].iloc[1] == pytest.approx(10 * 0.001)


@pytest.mark.slow
def test_resume_refuses_a_changed_sweep_and_a_second_run_without_it(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, "controllers: [tde_smc]\ngrid:\n  controllers.tde_smc.period: [0.001]\n")
    out = tmp_path / "out"
    assert cli("sweep", path, "--out", out, "-q").exit_code == 0
    again = cli("sweep", path, "--out", out, "-q")
    assert again.exit_code == 2 and "already holds the sweep 'tiny' (1 of 1 runs stored): --resume" in again.stderr
    assert cli("sweep", path, "--out", out, "-q", "--resume").exit_code == 0  # nothing left to do
    path.write_text(path.read_text().replace("[0.001]", "[0.001, 0.002]"))
    changed = cli("sweep", path, "--out", out, "-q", "--resume")
    assert changed.exit_code == 2
    assert "cannot resume, the sweep file changed since the sweep was started" in changed.stderr


def _dead_writer_prefix() -> str:
    """This host's temporary-name prefix for a writer process that has exited (its leftovers are stale)."""
    return tmp_prefix().replace(f"-{os.getpid()}-", f"-{dead_pid()}-")


SIX = "controllers: [tde_smc]\nsamples: 6\nseed: 3\ndraws:\n  plant.links.arm1.3.mass: {uniform: [10, 16]}\n"


def test_resume_reads_a_store_of_run_folders_and_runs_exactly_what_a_kill_left_undone(tmp_path: Path) -> None:
    """A store of the run-folder layout (every run a folder, no dataset: a store written before the dataset)
    and what a kill leaves in it, made on purpose: of six runs three stored, one half-written and one whole but
    not yet renamed in (both in a dead writer's .tmp-* directory), one not started, a half-written manifest
    copy and no summary. --resume runs exactly the three missing, keeps the stored ones, removes the leftovers."""
    path = sweep_file(tmp_path, SIX, duration=0.05)
    sweep, _ = load_sweep(path)
    with ThreadExecutor(1) as executor:
        first = run_sweep(sweep, tmp_path / "first", executor, keep=lambda _s, _c: True).root
    shutil.rmtree(first / "results")  # the folders alone
    out, root = tmp_path / "out", tmp_path / "out" / "tiny"
    shutil.copytree(first, root)  # a store this process has not written to (its first write cleans up)
    dead = _dead_writer_prefix()
    half = root / "s0003" / f"{dead}a1b2c3"
    (root / "s0003" / "tde_smc").rename(half)
    (half / "provenance.json").unlink()
    (root / "s0004" / "tde_smc").rename(root / "s0004" / f"{dead}d4e5f6")
    shutil.rmtree(root / "s0005")
    (root / f"{dead}{MANIFEST}").write_text('{"name": "ti')
    (root / "summary.md").unlink()
    kept = {p.parent.parent.name: p.stat().st_mtime_ns for p in root.glob("s*/tde_smc/metrics.json")}
    assert sorted(kept) == ["s0000", "s0001", "s0002"]
    with ThreadExecutor(1) as executor:
        resumed = run_sweep(sweep, out, executor, resume=True)
    assert sorted(o.name for o in resumed.outcomes) == ["s0003", "s0004", "s0005"]
    after = {p.parent.parent.name: p.stat().st_mtime_ns for p in root.glob("s*/tde_smc/metrics.json")}
    assert after == kept  # the stored runs were not run again; the new ones are rows (store: metrics)
    assert not list(root.rglob(".tmp-*"))  # the dead writer's leftovers are gone
    frame = summary_frame(root)
    assert len(frame) == 6 and set(frame["status"]) == {"ok"}
    assert sorted(read_table(root).to_pandas()["sample"]) == ["s0003", "s0004", "s0005"]  # the new runs' rows
    assert read_manifest(root)["samples"][5]["id"] == "s0005"


def _raw_rows(root: Path) -> pd.DataFrame:
    """Every row of every part of the dataset, as written (no run counted once)."""
    return pd.concat([pd.read_parquet(p) for p in sorted((root / "results").glob("part-*.parquet"))])


def test_resume_redoes_the_runs_of_a_torn_chunk_and_of_a_damaged_part_and_names_it(
    cli: Cli, tmp_path: Path, monkeypatch
) -> None:
    """Six runs in parts of 1, 2, 2 and 1 runs (the first run alone); what a kill and a bad disk leave: the
    last part torn while written (a dead writer's .tmp-* file), the second damaged in place. --resume names
    the damaged part in one line, sets it aside and makes its two runs and the torn chunk's one again; each
    run is then present once."""
    monkeypatch.setattr(sweep_table, "CHUNK_RUNS", 2)
    path = sweep_file(tmp_path, SIX, duration=0.05)
    sweep, _ = load_sweep(path)
    with ThreadExecutor(1) as executor:
        root = run_sweep(sweep, tmp_path / "out", executor).root
    parts = sorted((root / "results").glob("part-*.parquet"))
    assert [len(pd.read_parquet(p)) for p in parts] == [1, 2, 2, 1]
    second, third = parts[1], parts[3]
    torn = root / "results" / f"{_dead_writer_prefix()}{third.name}"
    torn.write_bytes(third.read_bytes()[:100])
    third.unlink()
    second.write_bytes(b"PAR1" + bytes(200) + b"PAR1")
    compare = cli("compare", root)
    assert compare.exit_code == 2 and compare.stderr.startswith(f"error: {second}: not a readable Parquet part")
    resumed = cli.process("sweep", path, "--out", tmp_path / "out", "--resume", "-q")  # a process of its own
    assert resumed.exit_code == 0, resumed.output
    line = f"damaged: {second}: not a readable Parquet part of the sweep's dataset ("
    assert resumed.stderr.startswith(line) and "set aside as .damaged-part-" in resumed.stderr, resumed.stderr
    assert len(resumed.stderr.splitlines()) == 1
    assert (root / "results" / f".damaged-{second.name}").is_file() and not torn.exists()
    rows = _raw_rows(root)
    assert sorted(rows["sample"]) == [f"s000{i}" for i in range(6)]  # each run once
    assert set(rows["status"]) == {"ok"}
    assert cli("compare", root).exit_code == 0


@pytest.mark.slow
def test_resume_after_a_kill_runs_exactly_the_missing_runs(cli: Cli, tmp_path: Path) -> None:
    body = "controllers: [tde_smc]\nsamples: 20\nseed: 3\ndraws:\n  plant.links.arm1.3.mass: {uniform: [10, 16]}\n"
    path = sweep_file(tmp_path, body, duration=60.0)  # 20 runs of a second or more: still going 10 s in
    out = tmp_path / "out"
    root = out / "tiny"
    proc = cli.popen("sweep", path, "--out", out, "--workers", "1", "-q", start_new_session=True)
    deadline = time.monotonic() + 300
    parts = root / "results"
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if parts.is_dir() and list(parts.glob("part-*.parquet")):  # the first run's part, written at once
                time.sleep(1.0)  # a run or two more, not yet written: a kill loses them, --resume makes them
                break
            time.sleep(0.01)
        assert proc.poll() is None, "the sweep finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # the whole process group: the CLI, the forkserver, the workers
    finally:
        proc.wait(timeout=30)
        proc.stdout.close()
        proc.stderr.close()
    assert not list(root.glob("s[0-9]*"))  # store: metrics: no run folders
    for entry in parts.iterdir():  # a kill leaves whole parts, or a hidden .tmp-* file, nothing else
        assert entry.name.startswith((".tmp-", "part-")), entry
    before = {p.name: p.stat().st_mtime_ns for p in parts.glob("part-*.parquet")}
    done = set(_raw_rows(root)["sample"])
    assert 1 <= len(done) < 20
    resumed = cli("sweep", path, "--out", out, "--resume", "-q")
    assert resumed.exit_code == 0, resumed.output
    assert {p.name: p.stat().st_mtime_ns for p in parts.glob("part-*.parquet") if p.name in before} == before
    rows = _raw_rows(root)
    assert sorted(rows["sample"]) == [f"s{i:04d}" for i in range(20)]  # every run present exactly once
    assert set(rows["status"]) == {"ok"}
    assert json.loads((root / MANIFEST).read_text())["samples"][0]["id"] == "s0000"


@pytest.mark.slow
def test_dask_gives_the_same_metrics_as_the_local_pool(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    body = "controllers: [ctc, tde_smc]\nsamples: 3\nseed: 5\ndraws:\n  plant.links.arm2.3.mass: {uniform: [10, 16]}\n"
    sweep, _ = load_sweep(sweep_file(tmp_path, body))
    with ProcessExecutor(2) as executor:
        local = run_sweep(sweep, tmp_path / "local", executor)
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        DaskExecutor(cluster) as executor,
    ):
        assert executor.workers == 2
        dask = run_sweep(sweep, tmp_path / "dask", executor)
    assert len(local.outcomes) == len(dask.outcomes) == 6
    assert set(local.frame["status"]) == {"ok"}
    columns = [c for c in local.frame.columns if c.startswith(("rms_", "peak_", "final_", "max_"))]
    pd.testing.assert_frame_equal(local.frame[columns], dask.frame[columns])


def test_a_sweep_file_is_validated_like_the_other_files(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, "grid:\n  seed: [1]\nstore: everything\ncolour: blue\n")
    with pytest.raises(SpacectlFileError) as info:
        load_sweep(path)
    lines = [str(p) for p in info.value.problems]
    assert any(line.startswith(f"{path}:5:8: store: must be one of") for line in lines), lines
    assert any(line.startswith(f"{path}:6:1: colour: unknown field") for line in lines), lines


@pytest.mark.slow
def test_case_d_as_a_sweep_equals_the_runs_written_out_by_hand(tmp_path: Path) -> None:
    sweep_text = (REPO / "scenarios" / "sweeps" / "case_d_delta.yaml").read_text()
    path = sweep_file(tmp_path, "", name="case_d_delta")  # the shortened Case C as base.yaml
    path.write_text(sweep_text.replace("scenario: ../paper/case_c.yaml", "scenario: base.yaml"))
    sweep, _ = load_sweep(path)
    with ThreadExecutor(2) as executor:
        result = run_sweep(sweep, tmp_path / "out", executor)
    short = {"simulation.duration": 0.2, "trajectory.duration": 0.2}
    case_d = load_scenario(PAPER / "case_d.yaml", overrides=short)
    by_period = {case_d.controllers[c].period: c for c in case_d.controllers}
    assert len(result.outcomes) == 4
    for sample in sweep.samples:
        stored = json.loads((result.root / sample.id / "tde_smc" / METRICS_FILE).read_text())
        by_hand = metrics(simulate(case_d, by_period[sample.values["controllers.tde_smc.period"]])).to_dict()
        assert stored["rms_error"] == by_hand["rms_error"]
        assert stored["rms_input"] == by_hand["rms_input"]
        assert is_run_dir(result.root / sample.id / "tde_smc")
        assert (result.root / sample.id / "tde_smc" / TIMESERIES_FILE).is_file()  # store: full


def test_validate_and_schema_know_sweep_files(cli: Cli, tmp_path: Path) -> None:
    good = sweep_file(tmp_path, "controllers: [tde_smc]\ngrid:\n  controllers.tde_smc.period: [0.001]\n")
    result = cli("validate", good, *sorted((REPO / "scenarios" / "sweeps").glob("*.yaml")))
    assert result.exit_code == 0, result.output
    assert result.stdout.count(": ok") == 3
    bad = sweep_file(tmp_path, "controllers: [tde_smc]\ngrid:\n  controllers.tde_smc.period: [-1.0]\n", name="bad")
    problem = refused(cli("validate", bad), bad)
    assert problem.text.startswith(f"{bad}:5:32: controllers.tde_smc.period: must be greater than 0"), problem
    schema = json.loads(cli("schema", "sweep").stdout)
    assert set(schema["properties"]) >= {"scenario", "grid", "draws", "samples", "seed", "store"}


@pytest.mark.slow
def test_a_failed_run_is_reported_not_stored_and_resume_retries_it(tmp_path: Path, monkeypatch) -> None:
    from spacectl.run import record

    path = sweep_file(tmp_path, "controllers: [ctc_smc, tde_smc]\ngrid:\n  controllers.tde_smc.period: [0.001]\n")
    sweep, _ = load_sweep(path)
    original = record.simulate

    def flaky(scenario, controller, **kwargs):
        if controller == "ctc_smc":
            raise FloatingPointError("solver blew up")
        return original(scenario, controller, **kwargs)

    monkeypatch.setattr(record, "simulate", flaky)
    with ThreadExecutor(2) as executor:
        first = run_sweep(sweep, tmp_path / "out", executor)
    failed = [o for o in first.outcomes if o.status == "error"]
    assert [(o.controller, o.error) for o in failed] == [("ctc_smc", "FloatingPointError: solver blew up")]
    assert not (first.root / "s0000" / "ctc_smc").exists()
    row = first.frame[first.frame["controller"] == "ctc_smc"].iloc[0]
    assert (row["status"], row["error"]) == ("error", "FloatingPointError: solver blew up")
    monkeypatch.setattr(record, "simulate", original)
    with ThreadExecutor(2) as executor:
        second = run_sweep(sweep, tmp_path / "out", executor, resume=True)
    assert [(o.name, o.controller, o.status) for o in second.outcomes] == [("s0000", "ctc_smc", "ok")]
    assert second.skipped == 1
    assert set(second.frame["status"]) == {"ok"}
