"""Validating a large sweep: ``spacectl validate`` of scenarios/sweeps/payload_mc.yaml with N draws, in a fresh
process (numba's on-disk cache warm), for N at the size up to which every sample is resolved
(spacectl.run.expand.FULL_CHECK) and for larger N, where each structure is resolved at its extremes.

Run by ``make bench``; ``--samples N ...`` sets the sizes (default 1000 10000 100000). The figure per sample
at FULL_CHECK is what every sample cost before sweeps were checked per structure (about 30 minutes for
100,000 samples on a shared machine); beyond it the time should grow with expanding the samples only.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from spacectl.run.expand import FULL_CHECK

ROOT = Path(__file__).resolve().parents[1]
PAYLOAD_MC = ROOT / "scenarios" / "sweeps" / "payload_mc.yaml"
SPACECTL = Path(sys.executable).with_name("spacectl")


def sweep_file(folder: Path, samples: int) -> Path:
    """payload_mc with ``samples`` draws per point, its scenario path absolute, its limit raised to fit."""
    scenario = (PAYLOAD_MC.parent / "../paper/case_c.yaml").resolve()
    text = PAYLOAD_MC.read_text().replace("scenario: ../paper/case_c.yaml", f"scenario: {scenario}")
    text = text.replace("samples: 200", f"samples: {samples}") + f"limits: {{samples: {max(samples, 1)}}}\n"
    path = folder / f"payload_mc_{samples}.yaml"
    path.write_text(text)
    return path


def seconds(path: Path) -> float:
    start = time.perf_counter()
    subprocess.run([str(SPACECTL), "validate", str(path)], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, nargs="+", default=[FULL_CHECK, 10_000, 100_000])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        seconds(sweep_file(Path(folder), 1))  # warm the caches
        floor = seconds(sweep_file(Path(folder), 1))
        print(f"spacectl validate of payload_mc (3 controllers), fresh process; 1 sample: {floor:.2f} s")
        print(f"{'samples':>8}  {'seconds':>8}  {'ms/sample beyond 1':>18}  check")
        for n in args.samples:
            t = seconds(sweep_file(Path(folder), n))
            kind = "every sample" if n <= FULL_CHECK else "per structure"
            print(f"{n:>8}  {t:>8.2f}  {1000 * (t - floor) / max(n - 1, 1):>18.3f}  {kind}")


if __name__ == "__main__":
    main()
