"""Time and size of a baseline of many runs: made, written, read back and checked (``--runs N``, default
100,000 runs of 9 DOFs, the paper robot's, over 200 scenarios like the payload sweep's).

Run by ``make bench``. The runs are held in memory (what ``spacectl baseline`` and ``check`` get from the
store: metrics, provenance, one ``scenario.yaml`` per scenario); reading 100,000 run folders from disk is
the store's cost, apart. Prints each step's wall time, the file's size and the peak memory.
"""

from __future__ import annotations

import argparse
import copy
import resource
import tempfile
import time
from pathlib import Path

from spacectl.files.yamlio import dump_yaml
from spacectl.store.runs import StoredRun
from spacectl.views.baseline import Tolerances, dump_baseline, make_baseline, read_baseline
from spacectl.views.check import check

DOFS = ("base_x", "base_y", "base_yaw", "arm1_j1", "arm1_j2", "arm1_j3", "arm2_j1", "arm2_j2", "arm2_j3")
CONTROLLERS = ("ctc", "ctc_smc", "tde_smc")


def runs(root: Path, n: int, scenarios: int) -> list[StoredRun]:
    """n runs of distinct values; the first run of each scenario has its scenario.yaml (the only one read)."""
    out = []
    for i in range(n):
        sample, controller = f"s{i // 3:06d}", CONTROLLERS[i % 3]
        sha = f"{i % scenarios:064x}"
        path = root / sample / controller
        if i < scenarios:
            path.mkdir(parents=True)
            doc = {"name": sample, "payload": {"arm1": {"plant": {"mass": 1.0 + i}}}, "simulation": {"duration": 4.0}}
            (path / "scenario.yaml").write_text(dump_yaml(doc), encoding="utf-8")
        metrics = {"scenario": sample, "controller": controller, "status": "ok", "diverged_at": None, "samples": 4001}
        for metric in ("rms_error", "rms_input", "peak_error", "final_error"):
            metrics[metric] = {d: (i + 1) * (j + 1) * 1.234567e-5 for j, d in enumerate(DOFS)}
        metrics["momentum_drift"] = {"linear": 1e-13 * (i + 1), "angular": 2e-13}
        prov = {"spacectl_version": "0.1.0", "git_commit": "c0ffee", "scenario_sha256": sha, "robot_sha256": "r"}
        out.append(StoredRun(path, copy.deepcopy(metrics), prov))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=100_000)
    parser.add_argument("--scenarios", type=int, default=200)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        start = time.perf_counter()
        stored = runs(root / "store", args.runs, args.scenarios)
        print(f"{args.runs} runs in memory: {time.perf_counter() - start:.1f} s")
        steps = {}
        start = time.perf_counter()
        document = make_baseline(stored, Tolerances(), "bench")
        steps["make (and read back in memory)"] = time.perf_counter() - start
        start = time.perf_counter()
        path = root / "baseline.json"
        path.write_text(dump_baseline(document), encoding="utf-8")
        steps["write"] = time.perf_counter() - start
        start = time.perf_counter()
        baseline = read_baseline(path)
        steps["read"] = time.perf_counter() - start
        start = time.perf_counter()
        result = check(baseline, stored)
        steps["check"] = time.perf_counter() - start
        assert result.passed, result.summary()
        for step, seconds in steps.items():
            print(f"  {step:32s} {seconds:7.1f} s")
        size = path.stat().st_size
        print(f"  file: {size / 2**20:.1f} MiB ({size / args.runs:.0f} bytes a run), {document['size']}")
        print(f"  peak memory (max RSS): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10:.0f} MiB")


if __name__ == "__main__":
    main()
