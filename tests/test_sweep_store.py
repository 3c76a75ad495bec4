"""The sweep's columnar dataset (spacectl.store.sweep_table): its rows and units, a run counted once, compare's
statistics per controller against pandas on the rows, baseline and check of a sweep store, --keep."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from support.cli import Cli

from spacectl.run.execute import run_sweep
from spacectl.run.executors import ThreadExecutor
from spacectl.run.expand import load_sweep
from spacectl.sim.result import Status
from spacectl.store.sweep import read_manifest
from spacectl.store.sweep_table import TableWriter, read_table

REPO = Path(__file__).resolve().parents[1]
MASS = "plant.links.arm1.3.mass"


def sweep_file(tmp_path: Path, body: str, duration: float = 0.05) -> Path:
    (tmp_path / "base.yaml").write_text(
        f"name: short\nextends: {REPO / 'scenarios' / 'paper' / 'case_c.yaml'}\n"
        f"simulation: {{duration: {duration}}}\ntrajectory: {{duration: {duration}}}\n"
    )
    path = tmp_path / "tiny.yaml"
    path.write_text(f"name: tiny\nscenario: base.yaml\n{body}")
    return path


BODY = f"""controllers: [ctc_smc, tde_smc]
grid:
  controllers.tde_smc.period: [0.001, 0.002]
samples: 4
seed: 5
draws:
  {MASS}: {{uniform: [10.0, 16.0]}}
"""


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished metrics-only sweep of 8 samples x 2 controllers (its store's root)."""
    folder = tmp_path_factory.mktemp("sweep")
    sweep, _ = load_sweep(sweep_file(folder, BODY))
    with ThreadExecutor(2) as executor:
        return run_sweep(sweep, folder / "out", executor, command=["test"]).root


def _rows(root: Path) -> pd.DataFrame:
    """The dataset's rows read with pandas alone, part by part."""
    return pd.concat([pd.read_parquet(p) for p in sorted((root / "results").glob("part-*.parquet"))])


def test_compare_of_a_sweep_is_the_spread_per_controller_as_pandas_computes_it(cli: Cli, made: Path) -> None:
    rows = _rows(made)
    assert len(rows) == 16 and set(rows["status"]) == {"ok"}
    values = {s["id"]: s["values"] for s in read_manifest(made)["samples"]}
    done = cli("compare", made, "--format", "json")
    assert done.exit_code == 0, done.output
    found = {c["controller"]: c for c in json.loads(done.stdout)["controllers"]}
    assert list(found) == ["ctc_smc", "tde_smc"]
    for controller, runs in rows.groupby("controller"):
        worst = runs[[c for c in runs.columns if c.startswith("rms_error.")]].max(axis=1)  # over the DOFs
        got = found[controller]
        assert (got["runs"], got["ok"], got["diverged"], got["failed"], got["missing"]) == (8, 8, 0, 0, 0)
        assert got["median"] == pytest.approx(worst.median(), rel=1e-15)
        for q in (0.05, 0.25, 0.75, 0.95):
            assert got[f"p{round(100 * q)}"] == pytest.approx(worst.quantile(q), rel=1e-15)
        assert got["worst"] == worst.max() and got["min"] == worst.min()
        sample = runs["sample"].iloc[int(worst.to_numpy().argmax())]
        assert got["worst_sample"] == sample and got["worst_values"] == values[sample]
    table = cli("compare", made, "--metric", "peak_input", env={"COLUMNS": "200"})
    assert table.exit_code == 0 and "max peak_input over the DOFs [N or N m]" in table.stdout, table.output
    assert table.stdout.count("s0") == 2  # one worst sample per controller, not a table per sample
    csv = cli("compare", made, "--format", "csv").stdout.splitlines()
    assert csv[0].endswith(f"worst_sample,controllers.tde_smc.period,{MASS}") and len(csv) == 3


def test_compare_of_a_sweep_refuses_what_it_cannot_show(cli: Cli, made: Path) -> None:
    for args, expected in [
        (("--metric", "sig.s"), "a sweep's table holds the indicators, not the law's signals"),
        (("--reference", made), "--reference: a sweep store is compared per controller"),
        ((made,), "a sweep store is compared on its own"),
    ]:
        done = cli("compare", made, *args)
        assert done.exit_code == 2 and expected in done.stderr, done.output
        assert len(done.stderr.splitlines()) == 1


def test_a_sweep_store_is_baselined_and_checked_from_its_rows(cli: Cli, made: Path, tmp_path: Path) -> None:
    baseline = tmp_path / "baseline.json"
    done = cli("baseline", made, "-o", baseline)
    assert done.exit_code == 0 and "16 runs" in done.stdout, done.output
    doc = json.loads(baseline.read_text())
    assert doc["size"]["runs"] == 16 and doc["size"]["scenarios"] == 8  # each sample's scenario once
    assert cli("check", made, "--baseline", baseline).exit_code == 0
    moved = tmp_path / "moved"  # the same store, one run's RMS error 1 % larger in its part
    import shutil

    shutil.copytree(made, moved / "tiny")
    part = sorted((moved / "tiny" / "results").glob("part-*.parquet"))[-1]
    table = pq.read_table(part)
    i = table.column_names.index("rms_error.arm1_j2")
    old = table.column(i).to_pylist()
    column = pa.array([old[0] * 1.01, *old[1:]], type=pa.float64())
    pq.write_table(table.set_column(i, table.field(i), column), part)
    label = f"{table.column('sample')[0]}/{table.column('controller')[0]}"
    failed = cli("check", moved / "tiny", "--baseline", baseline)
    assert failed.exit_code == 1, failed.output
    assert failed.stdout.startswith(f"{label}: ") and "1 of 16 runs differ" in failed.stdout, failed.stdout


def test_a_run_made_again_counts_once_and_units_are_in_the_schema(tmp_path: Path) -> None:
    manifest = {"name": "x", "fingerprint": "f" * 64, "grid": {"a": [1, 2]}, "draws": {}, "samples": [
        {"id": "s0", "values": {"a": 1}}, {"id": "s1", "values": {"a": 2}}]}  # fmt: skip
    metrics = {"status": "ok", "diverged_at": None, "rms_error": {"base_x": 2.0, "arm1_j1": 3.0}, "samples": 5,
               "momentum_drift": {"linear": 1e-14, "angular": 2e-14}}  # fmt: skip
    with TableWriter(tmp_path, manifest, every=1) as writer:
        writer.add("s0", "c", Status.ERROR, error="it failed")
        writer.add("s0", "c", Status.OK, metrics)  # made again by a resume
        writer.add("s1", "c", Status.ERROR, error="still failing")
        writer.add("s1", "c", Status.NOT_RUN)  # not a run made: no row
    assert len(list((tmp_path / "results").glob("part-*.parquet"))) == 3
    table = read_table(tmp_path).to_pandas()
    assert table[["sample", "status"]].to_dict("records") == [
        {"sample": "s0", "status": "ok"},
        {"sample": "s1", "status": "error"},
    ]
    assert pd.isna(table["error"][0]) and table["error"][1] == "still failing"
    row = table.iloc[0]
    assert (row["max_rms_error"], row["rms_error.arm1_j1"], row["a"], row["samples"]) == (3.0, 3.0, 1.0, 5)
    assert math.isnan(table.iloc[1]["max_rms_error"])
    schema = pq.read_schema(sorted((tmp_path / "results").glob("part-*.parquet"))[1])
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in schema}
    assert units["rms_error.base_x"] == "m" and units["rms_error.arm1_j1"] == "rad"
    assert units["max_rms_error"] == "m or rad" and units["momentum_drift.linear"] == "kg m/s"


def test_keep_names_runs_of_the_sweep_or_is_refused(cli: Cli, tmp_path: Path) -> None:
    path = sweep_file(tmp_path, BODY)
    done = cli("sweep", path, "--out", tmp_path / "out", "--keep", "s0003/ctc_smc,nothing*")
    assert done.exit_code == 2 and done.stderr.startswith("error: --keep nothing*: no run of the sweep"), done.output
    assert not (tmp_path / "out").exists()
