"""Readers consistent with writers, and the run as data: every read of a run sees one write (a writer
replacing the run in a loop in another process never makes a reader pair one write's metrics with another's
time series), a time series with values that are not finite is a broken run, ``load_run`` and
``RunResult.to_frame`` give a stored run back as it was simulated, and an ``--out`` that cannot be used is
one located line."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from support.cli import Cli
from support.fake_runs import DOC, PLANAR_DOFS, SPATIAL_DOFS, fake_run, prov

import spacectl
from spacectl.sim.metrics import rms
from spacectl.store.runs import (
    CHANGED,
    PROVENANCE_FILE,
    SCENARIO_FILE,
    TIMESERIES_FILE,
    CorruptRunError,
    MetricsOnlyError,
    NotARunError,
    RunChangedError,
    check_timeseries,
    load_run,
    read_run,
    read_timeseries,
    write_run,
)
from spacectl.views.report.collect import BrokenRunsError, collect

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent


def _rms_error(frame: pd.DataFrame, dofs: tuple[str, ...] = PLANAR_DOFS) -> dict[str, float]:
    """Eq. 43 of the series' e columns, as the store computes the metrics from the run."""
    values = rms(np.ascontiguousarray(frame[[f"e.{d}" for d in dofs]].to_numpy()))
    return dict(zip(dofs, values.tolist(), strict=True))


def _edit_series(path: Path, column: str, row: int, value: float) -> None:
    """Put ``value`` at ``row`` of ``column`` of a stored time series, its schema and metadata kept."""
    table = pq.read_table(path / TIMESERIES_FILE)
    values = table.column(column).to_numpy().copy()
    values[row] = value
    index = table.column_names.index(column)
    table = table.set_column(index, table.schema.field(index), pa.array(values, pa.float64()))
    pq.write_table(table, path / TIMESERIES_FILE)


# -- the run as data ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("dofs", "nq", "every", "diverged_at"),
    [(PLANAR_DOFS, None, 1, None), (SPATIAL_DOFS, len(SPATIAL_DOFS) + 1, 1, None), (PLANAR_DOFS, None, 3, 0.039)],
    ids=["planar", "spatial base", "decimated diverged"],
)
def test_load_run_gives_the_stored_run_back(tmp_path: Path, dofs, nq, every: int, diverged_at) -> None:
    run = fake_run(dofs, nq=nq, diverged_at=diverged_at)
    path = write_run(tmp_path, "synthetic", "ctl", run, DOC, prov(), timeseries_every=every)
    loaded = spacectl.load_run(path)
    assert isinstance(loaded, spacectl.sim.result.RunResult)
    pd.testing.assert_frame_equal(loaded.to_frame(), read_timeseries(path))
    kept = run.t[::every]
    pd.testing.assert_frame_equal(loaded.to_frame(), replace(run, t=kept, **{
        name: getattr(run, name)[::every] for name in ("q", "dq", "q_d", "dq_d", "F", "e")
    }).to_frame())  # fmt: skip
    assert (loaded.scenario, loaded.controller, loaded.dof_names) == ("synthetic", "ctl", tuple(dofs))
    assert (loaded.status, loaded.diverged_at, loaded.every) == (run.status, diverged_at, every)
    assert (loaded.period, loaded.substeps, loaded.wall_time) == (run.period, run.substeps, run.wall_time)
    np.testing.assert_array_equal(loaded.momentum_residual, run.momentum_residual)
    assert loaded.metrics == read_run(path).metrics and loaded.document == DOC
    assert loaded.provenance["scenario_sha256"] == prov()["scenario_sha256"] and loaded.provenance["run_id"]
    units = loaded.to_frame().attrs["spacectl"]["units"]
    assert units == read_timeseries(path).attrs["spacectl"]["units"]


@pytest.mark.slow
def test_a_simulated_run_stored_and_loaded_is_the_same_frame(tmp_path: Path) -> None:
    scenario = spacectl.load_scenario(
        ROOT / "scenarios/paper/case_a.yaml", overrides={"simulation.duration": 0.3, "trajectory.duration": 0.3}
    )
    simulated = spacectl.simulate(scenario, "tde_smc")
    (outcome,) = spacectl.run_scenarios(scenario, out=tmp_path, controllers=["tde_smc"])
    loaded = spacectl.load_run(outcome.path)
    pd.testing.assert_frame_equal(loaded.to_frame(), simulated.to_frame())
    assert loaded.metrics == outcome.metrics and loaded.document == scenario.document
    assert loaded.metrics["rms_error"] == _rms_error(loaded.to_frame(), scenario.robot.dof_names)
    assert list(loaded.to_frame().columns) == list(pq.read_schema(Path(outcome.path) / TIMESERIES_FILE).names)


def test_load_run_refuses_a_metrics_only_run_and_a_broken_one(tmp_path: Path) -> None:
    metrics_only = write_run(tmp_path, "synthetic", "lean", fake_run(), DOC, prov(), timeseries_every=None)
    with pytest.raises(MetricsOnlyError, match="a metrics-only run"):
        load_run(metrics_only)
    broken = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    (broken / SCENARIO_FILE).write_text("name: [unclosed\n")
    with pytest.raises(CorruptRunError) as info:
        load_run(broken)
    assert str(info.value).startswith(f"{broken / SCENARIO_FILE}:2:1: <root>: invalid YAML")


def test_reading_a_run_needs_no_kernels(tmp_path: Path) -> None:
    """``spacectl.load_run`` and ``to_frame`` leave numba unimported; every name of the public API resolves."""
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    code = (
        "import sys, spacectl\n"
        f"frame = spacectl.load_run({str(path)!r}).to_frame()\n"
        "assert frame.shape == (40, 31), frame.shape\n"
        "assert not [m for m in sys.modules if m == 'numba' or m.startswith('numba.')], 'numba imported'\n"
        "assert all(getattr(spacectl, name) is not None for name in spacectl.__all__)\n"
        "assert 'load_run' in spacectl.__all__ and 'numba' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# -- values that are not finite ----------------------------------------------------------------------


@pytest.mark.parametrize(("column", "value"), [("q.arm1_j1", np.nan), ("F.base_x", np.inf), ("e.base_y", -np.inf)])
def test_a_time_series_with_a_value_that_is_not_finite_is_broken(tmp_path: Path, column: str, value: float) -> None:
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    _edit_series(path, column, 7, value)
    reason = f"{column}: {value} at row 7 (t = 0.007 s), a stored value is not finite"
    with pytest.raises(CorruptRunError) as info:
        read_run(path, timeseries=True)
    assert str(info.value) == f"{path / TIMESERIES_FILE}: {reason}"
    assert str(check_timeseries(read_run(path))) == f"{path / TIMESERIES_FILE}: {reason}"
    for reader in (read_timeseries, load_run, lambda p: read_run(p).timeseries()):
        with pytest.raises(CorruptRunError, match="a stored value is not finite"):
            reader(path)


def test_a_diverged_run_may_end_on_the_input_that_stopped_it(tmp_path: Path) -> None:
    run = fake_run(n=12, diverged_at=0.011)
    stopped = replace(run, F=np.vstack([run.F[:-1], np.full(5, np.inf)]))
    path = write_run(tmp_path, "synthetic", "ctl", stopped, DOC, prov())
    assert check_timeseries(read_run(path)) is None and np.isinf(load_run(path).F[-1]).all()
    _edit_series(path, "F.base_x", 10, np.inf)  # not the last row
    assert "F.base_x: inf at row 10" in str(check_timeseries(read_run(path)))


@pytest.mark.slow
def test_a_report_names_a_series_with_nan_and_skips_it_when_asked(cli: Cli, tmp_path: Path) -> None:
    root = tmp_path / "runs"
    for controller in ("ctc", "tde_smc"):
        write_run(root, "synthetic", controller, fake_run(), DOC, prov())
    victim = root / "synthetic" / "ctc"
    _edit_series(victim, "dq.arm1_j2", 3, np.nan)
    out = tmp_path / "r.md"
    result = cli("report", root, "-o", out)
    assert (result.exit_code, out.exists()) == (2, False)
    line = f"{victim / TIMESERIES_FILE}: dq.arm1_j2: nan at row 3 (t = 0.003 s), a stored value is not finite"
    assert result.stderr.splitlines() == [f"error: {line}"]
    skipped = cli("report", root, "-o", out, "--skip-broken")
    assert skipped.exit_code == 0 and skipped.stderr.splitlines() == [f"skipped: {line}"] and out.is_file()


# -- one write per read ------------------------------------------------------------------------------


def test_a_run_replaced_after_it_was_read_is_never_paired_with_the_new_series(tmp_path: Path) -> None:
    run = fake_run()
    path = write_run(tmp_path, "synthetic", "ctl", run, DOC, prov())
    first = read_run(path)
    write_run(tmp_path, "synthetic", "ctl", replace(run, e=run.e * 3), DOC, prov(), force=True)
    with pytest.raises(RunChangedError) as info:
        first.timeseries()
    assert str(info.value) == f"{path / PROVENANCE_FILE}: {CHANGED}"
    assert check_timeseries(first).reason == CHANGED
    now = read_run(path)
    assert now.run_id != first.run_id and _rms_error(now.timeseries()) == now.metrics["rms_error"]
    assert now.metrics["rms_error"] != first.metrics["rms_error"]


def test_files_of_two_writes_in_one_directory_are_a_broken_run(tmp_path: Path) -> None:
    one = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    other = write_run(tmp_path / "other", "synthetic", "ctl", fake_run(), DOC, prov())
    (one / PROVENANCE_FILE).write_bytes((other / PROVENANCE_FILE).read_bytes())  # a hand-assembled run
    mine = json.loads(pq.read_schema(one / TIMESERIES_FILE).metadata[b"spacectl"])["run_id"]
    copied = json.loads((other / PROVENANCE_FILE).read_text())["run_id"]
    assert read_run(one).run_id == copied != mine  # metrics and provenance alone cannot tell
    with pytest.raises(CorruptRunError) as info:
        load_run(one)
    stamps = f"run_id {mine} here, {copied} in provenance.json"
    assert str(info.value) == f"{one / TIMESERIES_FILE}: of another write than provenance.json ({stamps})"


_WRITER = """
import itertools, sys
from dataclasses import replace
from pathlib import Path
sys.path.insert(0, sys.argv[3])
from support.fake_runs import DOC, fake_run, prov
from spacectl.store.runs import write_run
root, stop = Path(sys.argv[1]), Path(sys.argv[2])
base = fake_run(n=4000)
versions = [replace(base, e=base.e * k) for k in (1.0, 3.0)]  # same shape, other metrics
for i in itertools.count():
    if stop.exists():
        break
    write_run(root, "synthetic", "ctl", versions[i % 2], DOC, prov(), force=True)
    if i == 0:
        print("replaced", flush=True)
print(i, "writes", flush=True)
"""


@pytest.mark.slow
def test_readers_racing_a_writer_in_a_loop_see_one_write_each_time(tmp_path: Path) -> None:
    """A writer process replaces the run (``force``) in a loop; each read here pairs the metrics with the
    series of the same write (the series' RMS is the stored metric), or says the run changed while read."""
    root, stop = tmp_path / "runs", tmp_path / "stop"
    path = write_run(root, "synthetic", "ctl", fake_run(n=4000), DOC, prov())
    writer = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(root), str(stop), str(TESTS)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert writer.stdout is not None and writer.stdout.readline()  # it has replaced the run once
        reads, changed, seen = 0, 0, set()
        for i in range(20_000):
            try:
                stored = read_run(path)
                assert _rms_error(stored.timeseries()) == stored.metrics["rms_error"], "two writes paired"
                loaded = load_run(path)
                assert _rms_error(loaded.to_frame()) == loaded.metrics["rms_error"], "two writes paired"
                if i % 30 == 0:  # as a report reads it
                    (group,) = collect([root]).groups
                    assert _rms_error(group.timeseries(group.runs[0])) == group.runs[0].metrics["rms_error"]
            except (RunChangedError, BrokenRunsError) as exc:
                assert [b.reason for b in exc.broken] == [CHANGED]
                changed += 1
                continue
            seen |= {stored.run_id, loaded.provenance["run_id"]}
            reads += 1
            if reads >= 150 and len(seen) >= 20:
                break
        assert reads >= 150 and len(seen) >= 20, (reads, changed, len(seen))  # the writer replaced it meanwhile
    finally:
        stop.touch()
        said, _ = writer.communicate(timeout=60)
    assert writer.returncode == 0 and said.endswith(" writes\n"), said
    assert sorted(p.name for p in path.parent.iterdir()) == ["ctl"]  # nothing left of the swaps


# -- an --out that cannot be used ----------------------------------------------------------------------


def _loop(tmp_path: Path) -> Path:
    loop = tmp_path / "loop"
    os.symlink(loop, loop)
    return loop


def _dangling(tmp_path: Path) -> Path:
    link = tmp_path / "dangling"
    os.symlink(tmp_path / "nowhere", link)
    return link


def _loop_inside(tmp_path: Path) -> Path:
    return _loop(tmp_path) / "runs"


def _too_long(tmp_path: Path) -> Path:
    return tmp_path / ("x" * 300) / "runs"


OUTS = {
    "a symlink loop": (_loop, "{p} cannot be used: a symbolic link that loops"),
    "a loop above it": (_loop_inside, "{p.parent} cannot be used: a symbolic link that loops"),
    "a dangling symlink": (_dangling, "{p} cannot be used: a symbolic link that points to nothing"),
    "a name too long": (_too_long, "a name longer than the 255 bytes the file system allows (xxxx"),
}


@pytest.mark.parametrize("case", OUTS)
@pytest.mark.parametrize("command", ["run", "sweep"])
def test_an_out_that_cannot_be_used_is_one_line_and_exit_2(cli: Cli, tmp_path: Path, command: str, case: str) -> None:
    make, said = OUTS[case]
    out = make(tmp_path)
    given = ROOT / ("scenarios/paper/case_a.yaml" if command == "run" else "scenarios/sweeps/payload_mc.yaml")
    result = cli(command, given, "--out", out)
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"error: --out {out}: ") and said.format(p=out) in line, line
    assert "Traceback" not in result.output


@pytest.mark.parametrize(
    ("command", "name"), [("baseline", "b.json"), pytest.param("report", "r.html", marks=pytest.mark.slow)]
)
@pytest.mark.parametrize("case", ["a loop above it", "a dangling symlink", "a directory"])
def test_an_output_file_that_cannot_be_written_is_one_line_and_exit_2(
    cli: Cli, tmp_path: Path, command: str, name: str, case: str
) -> None:
    root = tmp_path / "runs"
    write_run(root, "synthetic", "ctl", fake_run(), DOC, prov())
    if case == "a directory":
        out = tmp_path / name
        out.mkdir()
        said = "is a directory"
    else:
        folder = _loop(tmp_path) if case == "a loop above it" else _dangling(tmp_path)
        out = folder / name
        said = f"{folder} cannot be used: a symbolic link that {'loops' if 'loop' in case else 'points to nothing'}"
    before = sorted(p.name for p in tmp_path.iterdir())
    result = cli(command, root, "-o", out)
    assert (result.exit_code, result.stderr.splitlines()) == (2, [f"error: {out}: {said}"])
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_check_timeseries_of_a_path_reads_the_run_with_it(tmp_path: Path) -> None:
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    assert check_timeseries(path) is None and check_timeseries(read_run(path)) is None
    assert (
        str(check_timeseries(path, samples=41)) == f"{path / TIMESERIES_FILE}: 40 rows, but metrics.json has 41 samples"
    )
    (path / PROVENANCE_FILE).write_text("[]")
    assert str(check_timeseries(path)) == f"{path / PROVENANCE_FILE}: must be a JSON object"
    lean = write_run(tmp_path, "synthetic", "lean", fake_run(), DOC, prov(), timeseries_every=None)
    assert check_timeseries(lean) is None
    stored = read_run(lean)
    shutil.rmtree(lean)
    assert check_timeseries(stored).reason.endswith("removed since it was read")
    with pytest.raises(NotARunError, match="no such directory"):
        check_timeseries(lean)
