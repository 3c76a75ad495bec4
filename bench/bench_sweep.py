"""Sweep throughput: ``spacectl sweep`` of scenarios/sweeps/payload_mc.yaml on the local process pool with
1 and 2 workers and on a Dask LocalCluster of 2 worker processes, each in a fresh process (numba's on-disk
cache warm), and the share of the time spent beyond the simulations themselves.

Run by ``make bench``. payload_mc is 200 draws x 3 controllers (about 6 minutes of simulation on one core);
``--samples N`` (default 20, i.e. 60 runs) draws N instead, with the same seed (the first N draws are
payload_mc's own). Overhead = 1 - (sum of the runs' simulation wall times) / (workers x elapsed): start-up,
loading and checking the sweep, starting the workers (and loading the compiled loops in each), scheduling,
writing the runs and the summary, and workers idle at the end. The simulation time a run takes is printed
too: when it grows with the workers, the cores were busy with other work (a shared machine), and the
speedup measures that rather than the sweep. ``--dask-in-process`` also times a sweep on a
LocalCluster started beforehand (the cost of starting a cluster set apart).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAYLOAD_MC = ROOT / "scenarios" / "sweeps" / "payload_mc.yaml"
SPACECTL = Path(sys.executable).with_name("spacectl")


def sweep_file(folder: Path, samples: int) -> Path:
    """payload_mc with ``samples`` draws, its scenario path made absolute."""
    text = PAYLOAD_MC.read_text()
    scenario = (PAYLOAD_MC.parent / "../paper/case_c.yaml").resolve()
    text = text.replace("scenario: ../paper/case_c.yaml", f"scenario: {scenario}").replace(
        "samples: 200", f"samples: {samples}"
    )
    path = folder / "payload_mc.yaml"
    path.write_text(text)
    return path


def simulated_seconds(root: Path) -> tuple[int, float, float]:
    """(runs, sum of simulation wall times, sum of compile/cache-load times) of a sweep directory."""
    provs = [json.loads(p.read_text()) for p in root.glob("s*/*/provenance.json")]
    return len(provs), sum(p["wall_time"] for p in provs), sum(p["compile_time"] or 0.0 for p in provs)


def time_cli(path: Path, args: list[str], workers: int) -> dict[str, float]:
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([str(SPACECTL), "sweep", str(path), "--out", out, "-q", *args], check=False)
        elapsed = time.perf_counter() - start
        runs, sim, compile_time = simulated_seconds(Path(out) / "payload_mc")
    return {"runs": runs, "elapsed": elapsed, "sim": sim, "compile": compile_time, "workers": workers, "load": load}


def time_dask_in_process(path: Path, workers: int) -> dict[str, float]:
    from distributed import LocalCluster

    from spacectl.run.execute import run_sweep
    from spacectl.run.executors import DaskExecutor
    from spacectl.run.expand import load_sweep

    load = os.getloadavg()[0]
    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        tempfile.TemporaryDirectory() as out,
    ):
        start = time.perf_counter()
        sweep, _ = load_sweep(path)
        with DaskExecutor(cluster) as executor:
            run_sweep(sweep, out, executor)
        elapsed = time.perf_counter() - start
        runs, sim, compile_time = simulated_seconds(Path(out) / "payload_mc")
    return {"runs": runs, "elapsed": elapsed, "sim": sim, "compile": compile_time, "workers": workers, "load": load}


def line(label: str, r: dict[str, float]) -> str:
    overhead = 1.0 - r["sim"] / (r["workers"] * r["elapsed"])
    return (
        f"  {label:34s} {r['runs']:4.0f} runs in {r['elapsed']:6.1f} s = {r['runs'] / r['elapsed']:5.2f} runs/s;"
        f" simulation {r['sim']:6.1f} s ({r['sim'] / r['runs']:.3f} s a run), compile/cache load {r['compile']:4.1f} s,"
        f" overhead {100 * overhead:4.1f} %; load average before {r['load']:.1f}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20, help="draws (payload_mc has 200; default 20)")
    parser.add_argument("--dask-in-process", action="store_true", help="also time a pre-started LocalCluster")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = sweep_file(Path(folder), args.samples)
        subprocess.run(
            [str(SPACECTL), "run", str(ROOT / "scenarios/paper/case_a.yaml"), "--out", folder, "--quiet"],
            check=False,
            stdout=subprocess.DEVNULL,
        )  # fmt: skip  (warm numba's on-disk cache)
        print(f"sweep payload_mc, {args.samples} draws x 3 controllers (Case C, 10 s simulated per run);"
              f" {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")  # fmt: skip
        one = time_cli(path, ["--workers", "1"], 1)
        print(line("local pool, 1 worker", one))
        two = time_cli(path, ["--workers", "2"], 2)
        print(line("local pool, 2 workers", two))
        dask = time_cli(path, ["--scheduler", "local", "--workers", "2"], 2)
        print(line("Dask LocalCluster (started by the CLI), 2", dask))
        if args.dask_in_process:
            print(line("Dask LocalCluster (running), 2", time_dask_in_process(path, 2)))
        speedup = one["elapsed"] / two["elapsed"]
        print(f"  speedup 2 workers / 1 worker: {speedup:.2f}x (target >= 1.8x)")
        print(f"  Dask / local pool (2 workers), elapsed: {dask['elapsed'] / two['elapsed']:.2f} (target <= 1.2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
