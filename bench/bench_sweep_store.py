"""The sweep store at scale: a TDE-SMC study of Case C's payload (payload_mc's draws, one controller) of N
runs, its dataset written by the real writer (:class:`spacectl.store.sweep_table.TableWriter`, in chunks, as
``spacectl sweep`` writes it) from synthetic outcomes (no simulation: metrics of the paper robot's 9 DOFs,
every indicator, drawn at random), then read as ``--resume`` reads it, compared and reported.

Run by ``make bench``; ``--runs N ...`` sets the sizes (default 10000 100000). For each size: the time to
expand the sweep and write its manifest, to write the rows, to read the store's state (what --resume does
first) and to plan every run, with the bytes per run the sweep's parent holds for the plan (traced); the
bytes on disk (the dataset, and per run what is beside it: the manifest, the sweep's own files); then
``spacectl compare`` and ``spacectl report`` of the store, each in a fresh process (numba never imported),
with its wall time and peak memory (max RSS). The load average is printed first: the times are of a
machine shared with whatever else runs.
"""

from __future__ import annotations

import argparse
import gc
import os
import random
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from spacectl.run.expand import load_sweep
from spacectl.run.plan import plan_sweep
from spacectl.sim.metrics import INDICATORS
from spacectl.store.sweep import StoreState, open_sweep, read_manifest, store_state
from spacectl.store.sweep_table import RESULTS, TableWriter

ROOT = Path(__file__).resolve().parents[1]
PAYLOAD_MC = ROOT / "scenarios" / "sweeps" / "payload_mc.yaml"
DOFS = ("base_x", "base_y", "base_yaw", "arm1_j1", "arm1_j2", "arm1_j3", "arm2_j1", "arm2_j2", "arm2_j3")
MEASURED = """
import resource, sys, time
from spacectl.cli import main
sys.argv = ["spacectl", *sys.argv[1:]]
start = time.perf_counter()
try:
    main()
except SystemExit as exc:
    code = exc.code
else:
    code = 0
print(f"{time.perf_counter() - start} {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss} {code}", file=sys.stderr)
"""


def sweep_file(folder: Path, runs: int) -> Path:
    """payload_mc with ``runs`` draws of TDE-SMC alone, its scenario path absolute, its limit raised to fit."""
    scenario = (PAYLOAD_MC.parent / "../paper/case_c.yaml").resolve()
    text = PAYLOAD_MC.read_text().replace("scenario: ../paper/case_c.yaml", f"scenario: {scenario}")
    text = text.replace("controllers: [ctc, ctc_smc, tde_smc]", "controllers: [tde_smc]")
    text = text.replace("samples: 200", f"samples: {runs}") + f"limits: {{samples: {max(runs, 1)}}}\n"
    path = folder / f"payload_mc_{runs}.yaml"
    path.write_text(text)
    return path


def metrics(rng: random.Random, sample: str) -> dict:
    """A run's metrics.json document: every indicator of the 9 DOFs, one run in 50 diverged."""
    if rng.random() < 0.02:
        empty = {i.name: None for i in INDICATORS if not i.optional}
        return {"scenario": sample, "controller": "tde_smc", "status": "diverged", "diverged_at": rng.uniform(1, 9),
                **empty, "momentum_drift": None, "samples": 10001}  # fmt: skip
    doc = {"scenario": sample, "controller": "tde_smc", "status": "ok", "diverged_at": None}
    for ind in INDICATORS:
        if not ind.optional:
            doc[ind.name] = {d: rng.lognormvariate(-6, 1) for d in DOFS}
    doc["momentum_drift"] = {"linear": rng.uniform(0, 1e-13), "angular": rng.uniform(0, 1e-13)}
    doc.update(samples=10001, period=0.001, substeps=1, chattering_hz=50.0, settled_after=5.0)
    return doc


def size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.is_dir() else path.stat().st_size


def measured(*args: str) -> tuple[float, float, int]:
    """(seconds, peak MiB, exit code) of ``spacectl ARGS`` in a fresh process."""
    done = subprocess.run([sys.executable, "-c", MEASURED, *args], capture_output=True, text=True, check=False)
    seconds, rss, code = done.stderr.strip().splitlines()[-1].split()
    return float(seconds), int(rss) / 2**10, int(code)


def bench(folder: Path, runs: int) -> None:
    print(f"{runs} runs (TDE-SMC, Case C, payload_mc's draws):")
    start = time.perf_counter()
    sweep, _ = load_sweep(sweep_file(folder, runs))
    with open_sweep(sweep, folder / "out", resume=False) as root:
        print(f"  expand, check and write the manifest   {time.perf_counter() - start:7.1f} s")
        man = read_manifest(root)
        rng = random.Random(runs)
        start = time.perf_counter()
        with TableWriter(root, man) as writer:
            for sample in man["samples"]:
                doc = metrics(rng, sample["id"])
                writer.add(sample["id"], "tde_smc", doc["status"], doc, None, rng.uniform(0.5, 2), 0.0)
        print(f"  write the rows ({writer.written} parts)           {time.perf_counter() - start:7.1f} s")
    start = time.perf_counter()
    state = store_state(root, read_manifest(root))
    assert len(state.stored) == runs
    print(f"  read the store's state (--resume)      {time.perf_counter() - start:7.1f} s")
    gc.collect()
    tracemalloc.start()  # the bytes the plan holds, exactly (resident memory would count freed arenas)
    start = time.perf_counter()
    plan = plan_sweep(sweep, root, ["spacectl", "sweep"], StoreState())  # every run to make
    gc.collect()
    planned, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"  plan every run                         {time.perf_counter() - start:7.1f} s")
    print(f"  the plan held by the sweep's parent: {planned / len(plan.jobs):.0f} B/run")
    del plan
    dataset, manifest = size(root / RESULTS), size(root / "sweep.json")
    beside = size(root) - dataset
    print(
        f"  disk: dataset {dataset / 2**20:.1f} MiB ({dataset / runs:.0f} B/run); beside it {beside / runs:.0f} B/run"
    )
    print(f"        (of which the manifest {manifest / runs:.0f} B/run)")
    for what, args in (
        ("compare", ("compare", str(root))),
        ("report", ("report", str(root), "-o", str(folder / "r.html"))),
    ):
        seconds, peak, code = measured(*args)
        assert code == 0, f"spacectl {' '.join(args)} exited {code}"
        print(f"  spacectl {what:8s} {seconds:7.1f} s, peak memory {peak:6.0f} MiB")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, nargs="+", default=[10_000, 100_000])
    args = parser.parse_args()
    print("load average " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    for runs in args.runs:
        with tempfile.TemporaryDirectory() as tmp:
            bench(Path(tmp), runs)


if __name__ == "__main__":
    main()
