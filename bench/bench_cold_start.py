"""Seconds from ``spacectl run`` to its first result with an empty compile cache, and after an edit to a
module that is not a kernel (the CLI): the compile-once property of spacectl/model/jitcache.py, measured.

Run by ``make bench``. The package is copied (times kept) into a temporary folder with a fresh cache folder,
so that neither the checkout nor the user's cache is touched. ``spacectl run`` of Case A (three controllers)
with one job prints a line per finished run on stderr; the first line's time is the first result.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper" / "case_a.yaml"


def timed_run(package_parent: Path, cache: Path, out: Path) -> tuple[float, float]:
    """(seconds to the first finished run, seconds to the end) of one ``spacectl run`` in a fresh process."""
    env = {**os.environ, "PYTHONPATH": str(package_parent), "XDG_CACHE_HOME": str(cache)}
    env.pop("NUMBA_CACHE_DIR", None)
    cmd = [sys.executable, "-c", "from spacectl.cli import main; main()", "run", str(SCENARIO), "--out", str(out)]
    start = time.perf_counter()
    proc = subprocess.Popen([*cmd, "--force", "--jobs", "1"], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    first = None
    assert proc.stderr is not None
    for line in proc.stderr:
        if first is None and ": ok in " in line:
            first = time.perf_counter() - start
    if proc.wait() != 0 or first is None:
        raise SystemExit(f"spacectl run failed (exit {proc.returncode})")
    return first, time.perf_counter() - start


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        parent, cache, out = Path(tmp) / "src", Path(tmp) / "cache", Path(tmp) / "runs"
        shutil.copytree(ROOT / "spacectl", parent / "spacectl", ignore=shutil.ignore_patterns("__pycache__"))
        import spacectl  # noqa: F401  (the copied package needs its installed dependencies only)

        first, total = timed_run(parent, cache, out)
        print(f"cold start (empty cache), Case A --jobs 1: first result after {first:.1f} s, all three {total:.1f} s")
        first, total = timed_run(parent, cache, out)
        print(f"warm (cache filled):                       first result after {first:.1f} s, all three {total:.1f} s")
        cli = parent / "spacectl" / "cli" / "app.py"
        cli.write_text(cli.read_text() + "\n# an edit to a module that is not a kernel\n")
        first, total = timed_run(parent, cache, out)
        print(f"after an edit to spacectl/cli/app.py:      first result after {first:.1f} s, all three {total:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
