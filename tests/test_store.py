"""The run store (spacectl.store.runs) and provenance records (spacectl.store.provenance), on synthetic runs."""

from __future__ import annotations

import itertools
import json
import os
import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from support.fake_runs import DOC, PLANAR_DOFS, SPATIAL_DOFS, fake_run, prov

from spacectl.sim.metrics import rms
from spacectl.store import runs as store
from spacectl.store.provenance import LIBRARIES, canonical_json, provenance, scenario_digest, utc_now
from spacectl.store.runs import (
    RUN_FILES,
    CorruptRunError,
    NotARunError,
    RunExists,
    configuration_names,
    find_runs,
    iter_runs,
    read_metrics,
    read_run,
    read_timeseries,
    write_run,
)

METRICS_KEYS = [
    "scenario",
    "controller",
    "status",
    "diverged_at",
    "rms_error",
    "rms_input",
    "peak_error",
    "final_error",
    "momentum_drift",
    "samples",
    "period",
    "substeps",
    "rms_error_settled",
    "peak_input",
    "input_energy",
    "input_tv",
    "input_hf_power",
    "saturated_time",
    "chattering_hz",
    "settled_after",
]


def snapshot(path: Path) -> dict[str, tuple[int, bytes]]:
    return {f: ((path / f).stat().st_mtime_ns, (path / f).read_bytes()) for f in RUN_FILES}


def test_layout_and_metrics_schema(tmp_path: Path) -> None:
    run = fake_run()
    path = write_run(tmp_path, "synthetic", "ctl", run, DOC, prov())
    assert path == tmp_path / "synthetic" / "ctl"
    assert sorted(p.name for p in path.iterdir()) == sorted(RUN_FILES)
    assert sorted(p.name for p in path.parent.iterdir()) == ["ctl"]  # no temporary left behind
    m = json.loads((path / "metrics.json").read_text())
    assert list(m) == METRICS_KEYS
    assert m["status"] == "ok" and m["diverged_at"] is None and m["samples"] == 40
    assert (m["period"], m["substeps"]) == (1e-3, 4)
    assert list(m["rms_error"]) == list(PLANAR_DOFS)
    assert set(m["momentum_drift"]) == {"linear", "angular"}
    assert read_metrics(path) == m


def test_timeseries_columns_values_and_units(tmp_path: Path) -> None:
    run = fake_run()
    path = write_run(tmp_path, "synthetic", "ctl", run, DOC, prov())
    df = read_timeseries(path)
    groups = ["q_d", "q", "dq_d", "dq", "F", "e"]
    assert list(df.columns) == ["t", *(f"{g}.{d}" for g in groups for d in PLANAR_DOFS)]
    np.testing.assert_array_equal(df["t"], run.t)
    for g, values in zip(groups, (run.q_d, run.q, run.dq_d, run.dq, run.F, run.e), strict=True):
        np.testing.assert_array_equal(df[[f"{g}.{d}" for d in PLANAR_DOFS]].to_numpy(), values)
    rms_e = rms(np.ascontiguousarray(df[[f"e.{d}" for d in PLANAR_DOFS]].to_numpy()))  # metrics follow from the series
    assert dict(zip(PLANAR_DOFS, rms_e.tolist(), strict=True)) == read_metrics(path)["rms_error"]
    meta = df.attrs["spacectl"]
    assert meta["dof_names"] == list(PLANAR_DOFS) and meta["configuration_names"] == list(PLANAR_DOFS)
    units = meta["units"]
    assert (units["t"], units["q.base_x"], units["q.base_yaw"], units["dq.base_y"]) == ("s", "m", "rad", "m/s")
    assert (units["F.base_x"], units["F.arm1_j1"], units["e.arm1_j2"]) == ("N", "N m", "rad")
    schema = pq.read_schema(path / "timeseries.parquet")
    assert schema.field("dq.arm1_j1").metadata == {b"unit": b"rad/s"}
    assert json.loads(schema.metadata[b"spacectl"])["units"] == units


def test_spatial_base_quaternion_columns(tmp_path: Path) -> None:
    run = fake_run(SPATIAL_DOFS, nq=len(SPATIAL_DOFS) + 1)
    df = read_timeseries(write_run(tmp_path, "synthetic", "ctl", run, DOC, prov()))
    coords = ["base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw", "arm1_j1"]
    assert [c for c in df.columns if c.startswith("q.")] == [f"q.{c}" for c in coords]
    assert [c for c in df.columns if c.startswith("dq.")] == [f"dq.{d}" for d in SPATIAL_DOFS]
    np.testing.assert_array_equal(df["q.base_qw"], run.q[:, 6])
    units = df.attrs["spacectl"]["units"]
    assert (units["q.base_qw"], units["q.base_z"], units["dq.base_rz"], units["F.base_rx"]) == (
        "1",
        "m",
        "rad/s",
        "N m",
    )


def test_configuration_names() -> None:
    assert configuration_names(PLANAR_DOFS, 5) == list(PLANAR_DOFS)
    with pytest.raises(ValueError, match="cannot name"):
        configuration_names(PLANAR_DOFS, 6)


def test_diverged_run_has_null_metrics(tmp_path: Path) -> None:
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(n=12, diverged_at=0.011), DOC, prov())
    m = read_metrics(path)
    assert list(m) == METRICS_KEYS
    assert m["status"] == "diverged" and m["diverged_at"] == 0.011 and m["samples"] == 12
    assert all(m[k] is None for k in ("rms_error", "rms_input", "peak_error", "final_error", "momentum_drift"))
    assert len(read_timeseries(path)) == 12


def test_existing_run_is_kept_unless_force(tmp_path: Path) -> None:
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    before = snapshot(path)
    with pytest.raises(RunExists, match="already exists"):
        write_run(tmp_path, "synthetic", "ctl", fake_run(n=5), DOC, prov())
    assert snapshot(path) == before
    inode = path.stat().st_ino
    assert write_run(tmp_path, "synthetic", "ctl", fake_run(n=5), DOC, prov(), force=True) == path
    assert read_metrics(path)["samples"] == 5 and path.stat().st_ino != inode
    assert sorted(p.name for p in path.parent.iterdir()) == ["ctl"]  # the old run was deleted


def test_failed_write_leaves_no_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def crash(*_args: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(store, "_write_parquet", crash)
    with pytest.raises(OSError, match="disk full"):
        write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    assert list((tmp_path / "synthetic").iterdir()) == []
    monkeypatch.undo()

    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    before = snapshot(path)
    monkeypatch.setattr(store, "_write_parquet", crash)
    with pytest.raises(OSError, match="disk full"):
        write_run(tmp_path, "synthetic", "ctl", fake_run(n=5), DOC, prov(), force=True)
    assert snapshot(path) == before
    assert sorted(p.name for p in path.parent.iterdir()) == ["ctl"]


def test_failed_swap_restores_the_old_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    before = snapshot(path)
    real_rename = os.rename

    def rename(src: os.PathLike[str], dst: os.PathLike[str]) -> None:
        name = Path(src).name
        if name.startswith(store.tmp_prefix()) and not name.startswith(store.tmp_prefix() + "old-"):  # moving in
            raise OSError("rename failed")
        real_rename(src, dst)

    monkeypatch.setattr(store.os, "rename", rename)
    monkeypatch.setattr(store, "_exchange", lambda a, b: False)  # the fallback where renameat2 is missing
    with pytest.raises(OSError, match="rename failed"):
        write_run(tmp_path, "synthetic", "ctl", fake_run(n=5), DOC, prov(), force=True)
    assert snapshot(path) == before


def test_force_swaps_in_one_step(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """On Linux the old and new run are exchanged atomically: os.rename is never needed for a replace."""
    path = write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    before = snapshot(path)

    def no_rename(src: os.PathLike[str], dst: os.PathLike[str]) -> None:
        raise AssertionError("a two-step replace was used")

    monkeypatch.setattr(store.os, "rename", no_rename)
    write_run(tmp_path, "synthetic", "ctl", fake_run(n=5), DOC, prov(), force=True)
    assert snapshot(path) != before
    assert [p.name for p in path.parent.iterdir()] == ["ctl"]  # nothing left beside it


def test_readers_accept_only_complete_runs(tmp_path: Path) -> None:
    write_run(tmp_path, "synthetic", "ctl", fake_run(), DOC, prov())
    write_run(tmp_path, "synthetic", "other", fake_run(), DOC, prov())
    partial = tmp_path / "synthetic" / "partial"
    partial.mkdir()
    for name in RUN_FILES[:3]:
        (partial / name).write_text("{}")
    hidden = tmp_path / "synthetic" / ".tmp-ctl-abc"
    hidden.mkdir()
    for name in RUN_FILES:
        (hidden / name).write_text("{}")
    runs = iter_runs(tmp_path, skip_broken=True)
    assert [(r.scenario, r.controller) for r in runs] == [("synthetic", "ctl"), ("synthetic", "other")]
    assert [r.controller for r in find_runs(tmp_path / "synthetic", skip_broken=True)] == ["ctl", "other"]
    with pytest.raises(CorruptRunError, match=r"partial/provenance\.json: missing"):
        find_runs(tmp_path / "synthetic")
    assert [r.controller for r in find_runs(tmp_path / "synthetic" / "ctl")] == ["ctl"]
    for bad in (partial, hidden, tmp_path / "nothing"):
        with pytest.raises(NotARunError):
            read_run(bad)
    with pytest.raises(NotARunError, match=r"partial/provenance\.json: missing"):
        read_metrics(partial)
    stored = read_run(tmp_path / "synthetic" / "ctl")
    assert stored.status == "ok" and stored.scenario_document() == DOC
    assert stored.provenance["scenario_sha256"] == scenario_digest(DOC)


@pytest.mark.parametrize("name", ["", "..", ".hidden", "a/b", "a b"])
def test_unsafe_names_are_refused(tmp_path: Path, name: str) -> None:
    with pytest.raises(ValueError, match="invalid"):
        write_run(tmp_path, name, "ctl", fake_run(), DOC, prov())
    with pytest.raises(ValueError, match="invalid"):
        write_run(tmp_path, "synthetic", name, fake_run(), DOC, prov())


def assert_no_partial_run(root: Path) -> None:
    """Every visible directory under the store is a complete run; the rest is .tmp-* only."""
    for scenario in root.iterdir():
        for entry in scenario.iterdir():
            if entry.name.startswith(".tmp-"):
                continue
            assert sorted(p.name for p in entry.iterdir()) == sorted(RUN_FILES), entry
            read_metrics(entry)
            read_timeseries(entry)


class Killed(BaseException):
    """Stands for a SIGKILL: raised at a chosen step, after the store's state on disk there was copied."""


# The store's steps that touch the disk: every file written or fsynced, directory made, renamed, swapped or
# removed. A kill lands between two of them (or inside one, which leaves a partial file in a .tmp-* directory,
# as hidden as the state before it).
STEPS = ("_write_synced", "_write_parquet", "_fsync", "_new_dir", "_exchange")


def kill_at(monkeypatch: pytest.MonkeyPatch, root: Path, step: int, left: Path) -> None:
    """At the store's ``step``-th disk step, copy ``root`` to ``left`` (what a kill there leaves) and raise
    :class:`Killed`; nothing the writer does after that (its clean-up) reaches ``left``."""
    count = itertools.count()

    def stepping(fn: Callable) -> Callable:
        def step_then(*args: object, **kwargs: object) -> object:
            if next(count) == step:
                shutil.copytree(root, left, symlinks=True)
                raise Killed
            return fn(*args, **kwargs)

        return step_then

    for name in STEPS:
        monkeypatch.setattr(store, name, stepping(getattr(store, name)))
    monkeypatch.setattr(store.os, "rename", stepping(os.rename))
    monkeypatch.setattr(store.shutil, "rmtree", stepping(shutil.rmtree))
    monkeypatch.setattr(store.os, "fsync", lambda fd: None)  # a kill is not a power cut: the flush to disk is moot


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2 exchange", "two renames"])
def test_a_kill_at_any_step_of_a_write_leaves_only_complete_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exchange: bool
) -> None:
    """A forced replace of a run, then a new run, killed at each of their disk steps in turn: the store left
    holds complete runs only; the replaced run is always there, old or new (with renameat2), or else whole in
    a hidden .tmp-* directory between the two renames of the fallback."""
    record = prov()
    first = tmp_path / "first"
    write_run(first, "synthetic", "ctl", fake_run(n=5), DOC, record)
    if not exchange:
        monkeypatch.setattr(store, "_exchange", lambda a, b: False)
    for step in itertools.count():
        root, left = tmp_path / f"store{step}", tmp_path / f"left{step}"
        shutil.copytree(first, root)
        with monkeypatch.context() as patched:
            kill_at(patched, root, step, left)
            try:
                write_run(root, "synthetic", "ctl", fake_run(), DOC, record, force=True)
                write_run(root, "synthetic", "new", fake_run(), DOC, record)
            except Killed:
                pass
            else:
                break  # past the last step: nothing was killed
        assert_no_partial_run(left)
        hidden = [p for p in (left / "synthetic").iterdir() if p.name.startswith(".tmp-")]
        whole_aside = any(sorted(q.name for q in p.rglob("*") if q.is_file()) == sorted(RUN_FILES) for p in hidden)
        assert (left / "synthetic" / "ctl").is_dir() or (not exchange and whole_aside), step
    assert step > 12  # every write, fsync and rename of both runs was a kill point
    assert [r.controller for r in iter_runs(root)] == ["ctl", "new"] and read_metrics(root / "synthetic" / "ctl")[
        "samples"
    ] == 40


def test_provenance_record() -> None:
    record = provenance(DOC, wall_time=1.25, started_at="2024-01-02T03:04:05.000000Z", command=["spacectl", "x"])
    assert record["scenario_sha256"] == scenario_digest(DOC) and re.fullmatch(r"[0-9a-f]{64}", scenario_digest(DOC))
    assert canonical_json({"b": 1, "a": [1.5, "é"]}) == '{"a":[1.5,"é"],"b":1}'
    assert scenario_digest({"a": 1, "b": 2}) == scenario_digest({"b": 2, "a": 1})
    assert record["wall_time"] == 1.25 and record["command"] == ["spacectl", "x"]
    assert record["started_at"] == "2024-01-02T03:04:05.000000Z"
    assert set(record["libraries"]) == set(LIBRARIES) and record["libraries"]["numpy"] == np.__version__
    assert record["python"]["version"] == ".".join(map(str, sys.version_info[:3]))
    assert record["spacectl_version"]
    if record["git_commit"] is not None:
        assert re.fullmatch(r"[0-9a-f]{40}", record["git_commit"]) and isinstance(record["git_dirty"], bool)
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}Z", utc_now())
    json.dumps(record, allow_nan=False)


def test_a_prismatic_dof_is_stored_in_metres_and_newtons(tmp_path: Path) -> None:
    """The units come from the robot's joint types (the run carries its prismatic DOFs): the time series' units,
    metrics.json's ``prismatic`` and compare's headers say m and N for it, rad and N m for its neighbours; a
    robot without one stores no such field (the paper's runs are unchanged)."""
    from dataclasses import replace

    from spacectl.views.compare import compare

    run = replace(fake_run(), prismatic=("arm1_j2",))
    path = store.write_run(tmp_path, "synthetic", "ctl", run, DOC, prov())
    units = {f.name: f.metadata[b"unit"].decode() for f in pq.read_schema(path / "timeseries.parquet")}
    assert [units[f"{p}.arm1_j2"] for p in ("q", "dq", "F", "e")] == ["m", "m/s", "N", "m"]
    assert [units[f"{p}.arm1_j1"] for p in ("q", "dq", "F", "e")] == ["rad", "rad/s", "N m", "rad"]
    assert json.loads((path / "metrics.json").read_text())["prismatic"] == ["arm1_j2"]
    stored = read_run(path)
    assert store.load_run(path).prismatic == ("arm1_j2",)
    assert compare([stored], "rms_input").header("arm1_j2") == "arm1_j2 [N]"
    assert compare([stored], "rms_error").header("arm1_j1") == "arm1_j1 [rad]"
    plain = store.write_run(tmp_path / "plain", "synthetic", "ctl", fake_run(), DOC, prov())
    assert "prismatic" not in json.loads((plain / "metrics.json").read_text())
