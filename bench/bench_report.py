"""Wall time of ``spacectl report`` on the paper store, in a fresh process, and the size of what it writes.

Run by ``make bench``. Uses ``runs/paper`` (made by ``make report``); without it, makes the store first
(about a minute). Prints the median of three HTML reports and one Markdown report, and the sizes (the HTML
must stay under 5 MB).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STORE = ROOT / "runs" / "paper"
SPACECTL = Path(sys.executable).with_name("spacectl")
PAPER = ["case_a", "case_b", "case_c", "case_d"]


def ensure_store() -> None:
    if STORE.is_dir() and any(STORE.iterdir()):
        return
    files = [str(ROOT / "scenarios" / "paper" / f"{name}.yaml") for name in PAPER]
    subprocess.run([str(SPACECTL), "run", *files, "--out", str(STORE), "--quiet"], check=True)
    one_ms = str(ROOT / "scenarios" / "paper" / "case_a_ctc_1ms.yaml")
    subprocess.run([str(SPACECTL), "run", one_ms, "--out", str(STORE), "--quiet"], check=False)


def seconds(out: Path) -> float:
    start = time.perf_counter()
    subprocess.run([str(SPACECTL), "report", str(STORE), "-o", str(out)], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    ensure_store()
    with tempfile.TemporaryDirectory() as tmp:
        html, md = Path(tmp) / "paper.html", Path(tmp) / "paper.md"
        times = [seconds(html) for _ in range(3)]
        md_time = seconds(md)
        figures = sum(p.stat().st_size for p in (Path(tmp) / "paper_figures").glob("*.svg"))
        size = html.stat().st_size
    print(f"spacectl report {STORE.relative_to(ROOT)} -o paper.html: median {statistics.median(times):.2f} s "
          f"(of {', '.join(f'{t:.2f}' for t in times)}), {size / 1e6:.2f} MB (limit 5 MB)")  # fmt: skip
    print(f"spacectl report {STORE.relative_to(ROOT)} -o paper.md: {md_time:.2f} s, figures {figures / 1e6:.2f} MB")
    if size >= 5e6:
        raise SystemExit(f"the paper report is {size / 1e6:.2f} MB, over 5 MB")


if __name__ == "__main__":
    main()
