"""A study at scale, made for real: the TDE-SMC payload Monte Carlo of Case C (payload_mc's draws, metrics
only) with ``--samples`` runs (100,000 by default), killed mid-way, resumed, then compared and reported.

Each step is a fresh ``spacectl`` process on ``--workers`` workers: the sweep, which is sent SIGKILL (its
whole process group, workers included: no grace, no clean-up) once ``--kill-at`` of the runs are in its
dataset; ``--resume``, which must make exactly the runs that are missing; ``compare`` and ``report`` of
the store. Reported for each: wall time, the peak of the process tree's proportional memory (PSS: a page
shared by the sweep's processes counted once) and resident memory (sampled every second from /proc), and
the process's own high-water mark (wait4); then the dataset's rows (every run once,
each sample's id unique), the bytes on disk of the dataset and, per run, of what lies beside it. numba's
cache is warmed first. Not run by ``make bench`` by default (an hour of CPU at 100,000 runs): ``make
bench-study``. The figures go to ``--json`` (runs/bench/study.json).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import pyarrow.dataset as ds

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_batch_mc as bmc  # siblings, not a package
import mujoco_payload_mc as mc

ROOT = Path(__file__).resolve().parents[1]


def rows(store: Path) -> int:
    """Rows in the store's dataset (Parquet metadata only), 0 before its first part."""
    files = sorted((store / "results").glob("*.parquet"))
    return ds.dataset([str(f) for f in files], format="parquet").count_rows() if files else 0


def tree_pss(root: int) -> int:
    """Proportional set size (bytes) of ``root`` and its descendants: each shared page counted once in all,
    split among the processes that map it (/proc/PID/smaps_rollup); 0 for processes gone meanwhile."""
    children: dict[int, list[int]] = {}
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            try:
                with open(f"/proc/{entry.name}/stat") as f:
                    children.setdefault(int(f.read().rsplit(")", 1)[1].split()[1]), []).append(int(entry.name))
            except OSError:
                continue
    total, todo = 0, [root]
    while todo:
        pid = todo.pop()
        todo.extend(children.get(pid, ()))
        try:
            with open(f"/proc/{pid}/smaps_rollup") as f:
                total += next(int(line.split()[1]) * 1024 for line in f if line.startswith("Pss:"))
        except (OSError, StopIteration):
            continue
    return total


def watched(cmd: list[str], kill_at_rows: int | None = None, store: Path | None = None) -> dict[str, Any]:
    """Run ``cmd`` in a process group of its own: wall seconds, exit status, peak memory (MB); with
    ``kill_at_rows``, the group is sent SIGKILL once the store's dataset holds that many rows."""
    start = time.perf_counter()
    process = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    peak, pss, killed, done = [0], [0], [None], threading.Event()

    def sample() -> None:
        last = 0.0
        while not done.wait(1.0):
            peak[0] = max(peak[0], bmc._tree_rss(process.pid))
            pss[0] = max(pss[0], tree_pss(process.pid))
            if kill_at_rows is not None and killed[0] is None and time.perf_counter() - last > 5.0:
                last = time.perf_counter()
                if rows(store) >= kill_at_rows:
                    killed[0] = rows(store)
                    os.killpg(process.pid, signal.SIGKILL)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    output = process.stdout.read() if process.stdout else b""
    _, status, usage = os.wait4(process.pid, 0)
    done.set()
    sampler.join()
    return {
        "wall": time.perf_counter() - start,
        "exit": os.waitstatus_to_exitcode(status),
        "peak_rss_mb": usage.ru_maxrss / 1024,
        "peak_tree_rss_mb": peak[0] / 2**20,
        "peak_tree_pss_mb": pss[0] / 2**20,
        "killed_at_rows": killed[0],
        "output": output.decode(errors="replace")[-1500:],
    }


def study(samples: int, workers: int, kill_at: float, folder: Path) -> dict[str, Any]:
    bmc.warm_caches(folder / "warm")
    sweep = mc.sweep_file(folder, samples, ("tde_smc",))
    out = folder / "out"
    store = out / "payload_mc"  # the sweep's folder in --out, by its name
    spacectl = str(bmc.SPACECTL)
    base = [spacectl, "sweep", str(sweep), "--out", str(out), "-q", "--workers", str(workers)]
    result: dict[str, Any] = {"samples": samples, "workers": workers, "load_before": os.getloadavg()[0]}
    result["sweep"] = watched(base, kill_at_rows=int(kill_at * samples), store=store)
    print(
        f"  sweep killed at {result['sweep']['killed_at_rows']} rows after {result['sweep']['wall']:.0f} s", flush=True
    )
    result["resume"] = watched([*base, "--resume"])
    print(f"  --resume: exit {result['resume']['exit']} after {result['resume']['wall']:.0f} s", flush=True)
    table = ds.dataset(str(store / "results"), format="parquet").to_table(columns=["sample"])
    ids = table.column("sample").to_pylist()
    result["rows"], result["unique_samples"] = len(ids), len(set(ids))
    result["compare"] = watched([spacectl, "compare", str(store)])
    result["report"] = watched([spacectl, "report", str(store), "-o", str(folder / "study.html")])
    apparent, _ = bmc.disk_bytes(store)
    dataset, _ = bmc.disk_bytes(store / "results")
    result["dataset_bytes_per_run"] = dataset / samples
    result["beside_bytes_per_run"] = (apparent - dataset) / samples
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--kill-at", type=float, default=0.4, help="fraction of the runs stored at the kill")
    parser.add_argument("--json", type=Path, default=ROOT / "runs" / "bench" / "study.json")
    args = parser.parse_args()
    print(f"TDE-SMC payload study of Case C, {args.samples} runs, {args.workers} workers; {os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory() as tmp:
        result = study(args.samples, args.workers, args.kill_at, Path(tmp))
    s, r = result["sweep"], result["resume"]
    made = s["wall"] + r["wall"]
    print(f"  runs made: {result['rows']} rows, {result['unique_samples']} samples once each; {made:.0f} s in all")
    print(f"  runs per second: {result['samples'] / made:.1f}")
    for step in ("sweep", "resume", "compare", "report"):
        x = result[step]
        print(
            f"  {step:8s} {x['wall']:8.1f} s  exit {x['exit']:>3}  peak tree PSS {x['peak_tree_pss_mb']:6.0f} MB"
            f"  (RSS {x['peak_tree_rss_mb']:6.0f} MB, own {x['peak_rss_mb']:6.0f} MB)"
        )
    dataset, beside = result["dataset_bytes_per_run"], result["beside_bytes_per_run"]
    print(f"  disk: dataset {dataset:.0f} B/run, beside it {beside:.0f} B/run")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1))
    ok = result["rows"] == result["unique_samples"] == args.samples and r["exit"] in (0, 1)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
