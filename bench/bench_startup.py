"""The fixed cost of ``spacectl run scenarios/paper/case_c.yaml`` outside the simulation, in fresh processes.

Run by ``make bench`` (``--repeats N``: fresh processes per figure, default 5; the median is shown). Every
figure comes from new interpreter processes with the on-disk caches warm (numba's machine code, Python's
bytecode, :data:`ENV`): what a user waits for when typing the command a second time.

- the floor: a bare ``python -c pass``, ``import numpy``, ``import numba`` and numba ready to load machine
  code from its cache (its target initialised);
- ``spacectl run case_c`` end to end (default threads, and ``--jobs 1``);
- a breakdown of the same work done step by step in one fresh process: importing the CLI, numba's target
  initialisation (which the first load from its cache does), loading and resolving the scenario, importing
  the Parquet writer, loading each law's compiled loop from numba's cache, simulating, the provenance
  record, the store writes (the runs one after the other, so each step is timed alone);
- the top contributors to the import time of the run (``python -X importtime``, self time by package).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE_C = ROOT / "scenarios" / "paper" / "case_c.yaml"
SPACECTL = Path(sys.executable).with_name("spacectl")
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
"""The children's environment: with Python's bytecode cache, as a user has it (a session with
PYTHONDONTWRITEBYTECODE=1 compiles spacectl's sources at every start, 0.06-0.08 s more)."""

# One fresh process doing what `spacectl run` does, step by step, printing each step's seconds as JSON.
BREAKDOWN = """
import json, sys, time
t0 = time.perf_counter()
import spacectl.cli
t_import = time.perf_counter()
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()  # what the first load from numba's cache does first (IK, in resolve)
t_numba = time.perf_counter()
from spacectl.scenario.load import load_scenario
from spacectl.store.provenance import provenance, utc_now
from spacectl.store.runs import write_run
try:
    from spacectl.store.runs import import_writer
except ImportError:  # a checkout from before import_writer (to compare with)
    def import_writer():
        import pyarrow.parquet
scenario = load_scenario(sys.argv[1])
t_load = time.perf_counter()
import_writer()
t_writer = time.perf_counter()
once = {"document_yaml": scenario.document_yaml} if hasattr(type(scenario), "document_yaml") else {}
t_yaml = time.perf_counter()
steps = {
    "import spacectl.cli": t_import - t0,
    "numba target init (first cache load)": t_numba - t_import,
    "scenario load + resolve": t_load - t_numba,
    "import the Parquet writer (pyarrow)": t_writer - t_load,
    "resolved scenario as YAML (once, if cached)": t_yaml - t_writer,
}
for name in scenario.controllers:
    started = utc_now()
    result = spacectl.simulate(scenario, name)
    steps[f"cache load: {name}"] = result.compile_time
    steps[f"simulate: {name}"] = result.wall_time
    t = time.perf_counter()
    prov = provenance(scenario.document, wall_time=result.wall_time, compile_time=result.compile_time,
                      started_at=started, command=sys.argv, robot_file=scenario.robot_file)
    steps[f"provenance: {name}"] = time.perf_counter() - t
    t = time.perf_counter()
    write_run(sys.argv[2], scenario.name, name, result, scenario.document, prov, force=True, **once)
    steps[f"store write: {name}"] = time.perf_counter() - t
steps["total in process"] = time.perf_counter() - t0
print(json.dumps(steps), flush=True)
import gc
gc.freeze()  # as spacectl's CLI leaves the process
"""


NUMBA_READY = (
    "import numba; from numba.core.registry import cpu_target; cpu_target.target_context.refresh(); "
    "import gc; gc.freeze()"
)
"""What any process pays before it can run code from numba's cache (the target init imports scipy.linalg),
leaving as spacectl's CLI does (without the interpreter's final collections)."""


def wall(cmd: list[str], repeats: int) -> float:
    """Median wall seconds of ``cmd`` in new processes (one warm-up run first, not counted)."""
    times = []
    for i in range(repeats + 1):
        start = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, cwd=ROOT, env=ENV)
        if i:
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def breakdown(repeats: int, out: str) -> dict[str, float]:
    """Median seconds of each step over ``repeats`` fresh processes (one warm-up first)."""
    runs = []
    for i in range(repeats + 1):
        start = time.perf_counter()
        cmd = [sys.executable, "-c", BREAKDOWN, str(CASE_C), out]
        done = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT, env=ENV)
        steps = json.loads(done.stdout.strip().splitlines()[-1])
        steps["process wall (with interpreter start)"] = time.perf_counter() - start
        if i:
            runs.append(steps)
    return {key: statistics.median(r[key] for r in runs) for key in runs[0]}


def import_contributors(out: str, top: int = 15) -> list[tuple[str, float]]:
    """(top-level package, self import ms) of ``spacectl run case_c`` under ``-X importtime``, largest first.

    importtime's own bookkeeping inflates the figures a little; they rank the contributors.
    """
    cmd = [sys.executable, "-X", "importtime", "-m", "spacectl.cli", "run", str(CASE_C), "--out", out]
    done = subprocess.run([*cmd, "--force", "--quiet"], check=True, capture_output=True, text=True, cwd=ROOT, env=ENV)
    self_us: Counter[str] = Counter()
    for line in done.stderr.splitlines():
        match = re.match(r"import time:\s+(\d+) \|\s+\d+ \|\s*(\S+)", line)
        if match:
            self_us[match.group(2).split(".")[0]] += int(match.group(1))
    return [(name, us / 1000) for name, us in self_us.most_common(top)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="fresh processes per figure (median)")
    args = parser.parse_args()
    n = args.repeats
    py = sys.executable
    with tempfile.TemporaryDirectory() as out:
        run = [str(SPACECTL), "run", str(CASE_C), "--out", out, "--force", "--quiet"]
        rows = [
            ("python -c pass", wall([py, "-c", "pass"], n)),
            ("python -c 'import numpy'", wall([py, "-c", "import numpy"], n)),
            ("python -c 'import numba'", wall([py, "-c", "import numba"], n)),
            ("  ... and its target initialised", wall([py, "-c", NUMBA_READY], n)),
            ("python -c 'import spacectl.cli'", wall([py, "-c", "import spacectl.cli"], n)),
            ("spacectl run case_c (default jobs)", wall(run, n)),
            ("spacectl run case_c --jobs 1", wall([*run, "--jobs", "1"], n)),
        ]
        steps = breakdown(n, out)
        imports = import_contributors(out)
    print(f"Start-up of spacectl run case_c, fresh processes, warm caches (median of {n})")
    print(f"{'command':44s} {'wall s':>8s}")
    for name, seconds in rows:
        print(f"{name:44s} {seconds:8.3f}")
    print()
    print("Breakdown, one fresh process doing the run's steps in turn (runs one after the other)")
    print(f"{'step':44s} {'s':>8s}")
    for name, seconds in steps.items():
        print(f"{name:44s} {seconds:8.3f}")
    print()
    print("Import self time by top-level package, spacectl run case_c under -X importtime (ms, inflated)")
    for name, ms in imports:
        print(f"{name:44s} {ms:8.1f}")


if __name__ == "__main__":
    main()
