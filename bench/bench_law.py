"""The cost of each control law: ``spacectl bench-law`` on the paper's Case C (a planar base, two 3-link arms)
and on the servicer capture (a spatial base with a UR5 and a Panda read from their URDF files).

Run by ``make bench``. Each figure is ``bench-law``'s: the law's ns per call in compiled code over the
states of its own closed-loop run (the empty loop taken off; median and spread over the repeats), beside
the plant's RK4 steps per sample and the whole loop's step, so that the paper's claim that its TDE-SMC is
"simpler and more efficient" than CTC and CTC-SMC is read next to what each law costs the loop. The
figures depend on the machine and its load: the load average is printed with them. ``--rounds N`` runs
the command N times (default 3), in fresh processes, and prints each round's table.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPACECTL = Path(sys.executable).with_name("spacectl")
SCENARIOS = (ROOT / "scenarios" / "paper" / "case_c.yaml", ROOT / "scenarios" / "studies" / "servicer_capture.yaml")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=3, help="fresh bench-law processes per scenario")
    parser.add_argument("--calls", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    for scenario in SCENARIOS:
        medians: dict[str, list[float]] = {}
        for i in range(args.rounds):
            cmd = [
                str(SPACECTL),
                "bench-law",
                str(scenario),
                "--calls",
                str(args.calls),
                "--repeats",
                str(args.repeats),
            ]
            doc = json.loads(
                subprocess.run([*cmd, "--format", "json"], check=True, capture_output=True, text=True).stdout
            )
            load = doc["load_average"][0] if doc["load_average"] else float("nan")
            print(f"{doc['scenario']}, round {i + 1} (load average {load:.2f}, {doc['cpus']} CPUs)")
            heads = (
                ("law ns/call", 12),
                ("spread", 13),
                ("plant ns/sample", 16),
                ("loop ns/sample", 15),
                ("law share", 10),
            )
            print(f"  {'controller':<10}" + "".join(f" {h:>{w}}" for h, w in heads))
            for c in doc["controllers"]:
                law = c["law"]
                medians.setdefault(c["controller"], []).append(law["median_ns"])
                spread = f"{law['min_ns']:.0f}-{law['max_ns']:.0f}"
                plant = c["plant_per_sample"]["median_ns"]
                print(
                    f"  {c['controller']:<10} {law['median_ns']:>12.0f} {spread:>13} {plant:>16.0f}"
                    f" {c['loop_ns_per_sample']:>15.0f} {100 * c['law_share']:>9.1f}%"
                )
        summary = ", ".join(f"{name} {min(v):.0f}-{max(v):.0f}" for name, v in medians.items())
        print(f"  law ns/call over the {args.rounds} rounds (their medians, least-greatest): {summary}")
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
