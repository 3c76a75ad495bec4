"""The payload Monte Carlo of Case C side by side: ``spacectl sweep`` of scenarios/sweeps/payload_mc.yaml
against the same study scripted on MuJoCo's batch API (bench/mujoco_payload_mc.py), in one run.

Run by ``make bench`` (300 samples: 900 runs, three controllers). For each number of samples (``--samples
100 1000 10000``; the first N of payload_mc's seeded draws, the same for both), each side runs in a fresh
process on the same cores: ``spacectl sweep --workers W`` for W in ``--workers`` (1 2) and the MuJoCo
script with W batch threads, alternated (spacectl W=1, MuJoCo 1, spacectl 2, MuJoCo 2), ``--rounds`` times;
the figures are medians over the rounds. Reported: wall time of the whole process (start-up, the study,
its results written), runs per second, the ratio spacectl / MuJoCo at the same W (the issue's target:
<= 0.25 at 300 samples and above, three controllers), the peak resident memory (the process's own
high-water mark with its workers', from wait4, and the sum over its process tree sampled every 0.1 s from
/proc) and the disk per run of spacectl's store. The MuJoCo side's study is prepared beforehand, with
spacectl (the sweep expanded, the models exported: bench/mujoco_payload_mc.py's ``prepare``), and not
timed: the timed process imports numpy and MuJoCo alone. numba's on-disk cache is warmed first, so that
neither side pays a compilation. ``--controllers tde_smc`` runs the model-free law alone. The table is
printed and written as JSON (``--json``, default runs/bench/batch_mc.json).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mujoco_payload_mc as mc  # a sibling script, not a package

ROOT = Path(__file__).resolve().parents[1]
SPACECTL = Path(sys.executable).with_name("spacectl")
PAGE = os.sysconf("SC_PAGE_SIZE")


def _tree_rss(root: int) -> int:
    """Resident bytes of ``root`` and its descendants, from /proc (0 for processes gone meanwhile)."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            with open(f"/proc/{entry.name}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        pid = int(entry.name)
        children.setdefault(int(fields[1]), []).append(pid)  # fields[1]: the parent's pid
        rss[pid] = int(fields[21]) * PAGE  # fields[21]: rss in pages
    total, todo = 0, [root]
    while todo:
        pid = todo.pop()
        total += rss.get(pid, 0)
        todo.extend(children.get(pid, ()))
    return total


def measure(cmd: list[str]) -> dict[str, Any]:
    """Run ``cmd``: its wall seconds, exit status, peak RSS (wait4's high-water mark of the process and the
    children it waited for, and the peak of its whole tree's sum, sampled) in MB."""
    start = time.perf_counter()
    process = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    peak = [0]
    done = threading.Event()

    def sample() -> None:
        while not done.wait(0.1):
            peak[0] = max(peak[0], _tree_rss(process.pid))

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    output = process.stdout.read() if process.stdout else b""
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    done.set()
    sampler.join()
    process.returncode = os.waitstatus_to_exitcode(status)
    return {
        "wall": wall,
        "exit": process.returncode,
        "peak_rss_mb": usage.ru_maxrss / 1024,  # KiB on Linux
        "peak_tree_rss_mb": peak[0] / 2**20,
        "output": output.decode(errors="replace")[-2000:],
    }


def disk_bytes(folder: Path) -> tuple[int, int]:
    """(apparent bytes, allocated bytes) of every file under ``folder``."""
    apparent = allocated = 0
    for dirpath, _, files in os.walk(folder):
        for name in files:
            st = os.lstat(os.path.join(dirpath, name))
            apparent += st.st_size
            allocated += st.st_blocks * 512
    return apparent, allocated


def spacectl_sweep(sweep: Path, workers: int, runs: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as out:
        row = measure([str(SPACECTL), "sweep", str(sweep), "--out", out, "-q", "--workers", str(workers)])
        apparent, allocated = disk_bytes(Path(out))
    row.update(disk_per_run=apparent / runs, disk_per_run_allocated=allocated / runs)
    return row


def mujoco_script(study: Path, threads: int, folder: Path) -> dict[str, Any]:
    out = folder / f"mujoco_{threads}.npz"
    script = Path(mc.__file__)
    row = measure([sys.executable, str(script), "--study", str(study), "--threads", str(threads), "--out", str(out)])
    if row["exit"] == 0:
        results = np.load(out)
        row["loops"] = {k.split(".")[0]: float(results[k]) for k in results.files if k.endswith(".wall")}
        row["diverged"] = int(sum(np.isfinite(results[k]).sum() for k in results.files if k.endswith(".diverged_at")))
    return row


def warm_caches(folder: Path) -> None:
    """numba's on-disk cache of the three laws' loops filled (a Case C run of each, 0.1 s simulated)."""
    cmd = [str(SPACECTL), "run", str(ROOT / "scenarios/paper/case_c.yaml"), "--out", str(folder), "--quiet"]
    subprocess.run([*cmd, "--set", "simulation.duration=0.1"], check=False, stdout=subprocess.DEVNULL)


def study_rows(samples: int, controllers: tuple[str, ...], workers: list[int], rounds: int) -> list[dict[str, Any]]:
    """Every measurement at ``samples`` draws, spacectl and MuJoCo alternated, ``rounds`` times."""
    runs = samples * len(controllers)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        warm_caches(folder / "warm")
        sweep = mc.sweep_file(folder, samples, controllers)
        start = time.perf_counter()
        study = folder / "study.json"
        study.write_text(json.dumps(mc.prepare(sweep)))
        print(f"  MuJoCo study prepared with spacectl in {time.perf_counter() - start:.1f} s (not timed)")
        for r in range(rounds):
            for w in workers:
                for tool, run in (
                    ("spacectl", lambda w=w: spacectl_sweep(sweep, w, runs)),
                    ("mujoco", lambda w=w: mujoco_script(study, w, folder)),
                ):
                    load = os.getloadavg()[0]
                    row = run()
                    row.update(tool=tool, workers=w, samples=samples, runs=runs, round=r, load_before=load)
                    rows.append(row)
                    status = "" if row["exit"] in (0, 1) else f" (exit {row['exit']}: {row['output'][-300:]})"
                    print(f"  round {r + 1}: {tool:8s} W={w} {row['wall']:8.1f} s{status}", flush=True)
    return rows


def summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Medians over the rounds, per (samples, workers, tool), with the ratio spacectl / MuJoCo."""
    table = []
    keys = sorted({(r["samples"], r["workers"]) for r in rows})
    for samples, w in keys:
        entry: dict[str, Any] = {"samples": samples, "workers": w}
        for tool in ("spacectl", "mujoco"):
            mine = [r for r in rows if (r["samples"], r["workers"], r["tool"]) == (samples, w, tool)]
            wall = statistics.median(r["wall"] for r in mine)
            entry[tool] = {
                "wall": wall,
                "walls": [r["wall"] for r in mine],
                "runs_per_s": mine[0]["runs"] / wall,
                "peak_rss_mb": max(r["peak_rss_mb"] for r in mine),
                "peak_tree_rss_mb": max(r["peak_tree_rss_mb"] for r in mine),
                "exit": [r["exit"] for r in mine],
            }
            if tool == "spacectl":
                entry[tool]["disk_per_run"] = statistics.median(r["disk_per_run"] for r in mine)
                entry[tool]["disk_per_run_allocated"] = statistics.median(r["disk_per_run_allocated"] for r in mine)
        entry["runs"] = mine[0]["runs"]
        entry["ratio"] = entry["spacectl"]["wall"] / entry["mujoco"]["wall"]
        paired = [
            a["wall"] / b["wall"]
            for a in rows
            for b in rows
            if a["tool"] == "spacectl" and b["tool"] == "mujoco"
            and (a["samples"], a["workers"], a["round"]) == (b["samples"], b["workers"], b["round"])
        ]  # fmt: skip
        entry["ratio_paired_median"] = statistics.median(paired)
        table.append(entry)
    return table


def print_table(table: list[dict[str, Any]], controllers: tuple[str, ...]) -> None:
    print(f"\n  payload_mc ({', '.join(controllers)}) on {os.cpu_count()} CPUs; wall of the whole process, medians")
    head = (f"  {'samples':>7} {'runs':>6} {'W':>2} | {'spacectl s':>10} {'runs/s':>7} {'RSS MB':>7} {'tree MB':>7}"
            f" {'disk B/run':>10} | {'MuJoCo s':>9} {'runs/s':>7} {'RSS MB':>7} | {'ratio':>6}")  # fmt: skip
    print(head)
    print("  " + "-" * (len(head) - 2))
    for e in table:
        s, m = e["spacectl"], e["mujoco"]
        print(
            f"  {e['samples']:>7} {e['runs']:>6} {e['workers']:>2} | {s['wall']:>10.1f} {s['runs_per_s']:>7.2f}"
            f" {s['peak_rss_mb']:>7.0f} {s['peak_tree_rss_mb']:>7.0f} {s['disk_per_run']:>10.0f} |"
            f" {m['wall']:>9.1f} {m['runs_per_s']:>7.2f} {m['peak_rss_mb']:>7.0f} | {e['ratio']:>6.2f}"
        )
    print("  ratio: spacectl wall / MuJoCo wall at the same W (workers / batch threads); target <= 0.25 at >= 300")
    print("  RSS: the process's high-water mark (with its workers'); tree: the peak of the sum over its processes")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, nargs="+", default=[300], help="draws, e.g. 100 1000 10000 (300)")
    parser.add_argument("--controllers", nargs="+", default=list(mc.CONTROLLERS), choices=mc.CONTROLLERS)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="workers / threads (1 2)")
    parser.add_argument("--rounds", type=int, default=1, help="alternated rounds, medians reported (1)")
    parser.add_argument("--json", type=Path, default=ROOT / "runs" / "bench" / "batch_mc.json")
    args = parser.parse_args()
    controllers = tuple(args.controllers)
    print(f"payload Monte Carlo side by side: spacectl sweep and the MuJoCo batch script; {os.cpu_count()} CPUs,"
          f" load average {os.getloadavg()[0]:.1f}")  # fmt: skip
    rows = []
    for samples in args.samples:
        print(f" {samples} samples x {len(controllers)} controllers")
        rows += study_rows(samples, controllers, args.workers, args.rounds)
    table = summary(rows)
    print_table(table, controllers)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    document = {"controllers": list(controllers), "cpus": os.cpu_count(), "table": table, "rows": rows}
    args.json.write_text(json.dumps(document, indent=1))
    print(f"  written: {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
