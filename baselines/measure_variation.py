"""Measure how much the paper runs' metrics vary: the evidence behind ``baselines/paper.tolerances.yaml``.

Runs the paper's scenarios under each variation into ``OUT/<variation>/`` and prints, per indicator, the
largest relative and absolute change of any run's value against the first store, and whether every
status, divergence time and sample count stayed the same:

``first``, ``rerun``   the same command twice (``-j 2``)
``j1``                 ``-j 1`` with single-threaded BLAS and numba
``generic_cpu``        numba machine code for a generic CPU (no AVX, no FMA), in a cache of its own
``ulp_initial``        the initial joint angles and base position moved by one ulp (round-off stand-in)
``ulp_inertia``        every mass and inertia of the robot moved by one ulp (round-off in every step)
``clone``              with ``--clone``: a git clone of this checkout's HEAD in ``OUT/clone``, a fresh venv
                       (``make install``) and a fresh numba cache

Usage:  .venv/bin/python baselines/measure_variation.py OUT [--clone]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from spacectl.views.check import METRICS
from spacectl.scenario.load import dump_yaml, resolved_document
from spacectl.store.runs import iter_runs

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = [REPO / "scenarios" / "paper" / f"{n}.yaml" for n in ("case_a", "case_b", "case_c", "case_d")]
SCENARIOS.append(REPO / "scenarios" / "paper" / "case_a_ctc_1ms.yaml")
SINGLE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def _up(x: float) -> float:
    return math.nextafter(x, math.inf)


def _ulp_initial(doc: dict[str, Any]) -> None:
    initial = doc["initial"]
    initial["joints_deg"] = {arm: [_up(x) for x in q] for arm, q in initial["joints_deg"].items()}
    initial["base"]["position"] = [_up(x) for x in initial["base"]["position"]]


def _ulp_inertia(node: Any) -> Any:
    if isinstance(node, dict):
        return {
            k: _up(v) if k in ("mass", "xx", "yy", "zz") and isinstance(v, float) else _ulp_inertia(v)
            for k, v in node.items()
        }
    if isinstance(node, list):
        return [_ulp_inertia(v) for v in node]
    return node


def _perturbed(out: Path, name: str) -> list[Path]:
    """The paper scenarios, resolved and perturbed, written to ``out/scenarios_<name>/``."""
    folder = out / f"scenarios_{name}"
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for source in SCENARIOS:
        doc = resolved_document(source)
        if name == "ulp_initial":
            _ulp_initial(doc)
        else:
            doc["robot"] = _ulp_inertia(doc["robot"])
        path = folder / source.name
        path.write_text(dump_yaml(doc), encoding="utf-8")
        paths.append(path)
    return paths


def _run(spacectl: Path, scenarios: list[Path], store: Path, jobs: int, env: dict[str, str] | None = None) -> None:
    command = [str(spacectl), "run", *map(str, scenarios), "--out", str(store), "--force", "--quiet", "-j", str(jobs)]
    done = subprocess.run(command, env={**os.environ, **(env or {})}, check=False)
    if done.returncode not in (0, 1):  # 1: the 1 ms CTC diverges, as it must
        sys.exit(f"{' '.join(command)} exited {done.returncode}")


def _clone(out: Path) -> Path:
    clone = out / "clone"
    if not clone.exists():
        subprocess.run(["git", "clone", "--quiet", str(REPO), str(clone)], check=True)
    done = subprocess.run(["make", "-C", str(clone), "install"], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        sys.exit(f"make install in {clone} failed:\n{done.stderr}")
    return clone / ".venv" / "bin" / "spacectl"


def _metrics(store: Path) -> dict[str, dict[str, Any]]:
    return {f"{r.scenario}/{r.controller}": r.metrics for r in iter_runs(store)}


def _compare(first: dict[str, dict[str, Any]], other: dict[str, dict[str, Any]]) -> tuple[bool, dict[str, list[float]]]:
    """(same statuses, times and samples; per metric [max relative change, max absolute change])."""
    same = set(first) == set(other)
    worst = {m: [0.0, 0.0] for m in METRICS}
    for label, a in first.items():
        b = other.get(label)
        if b is None:
            continue
        same = same and all(a[k] == b[k] for k in ("status", "diverged_at", "samples"))
        for metric in METRICS:
            for dof, x in (a[metric] or {}).items():
                y = (b[metric] or {}).get(dof, math.nan)
                change = abs(y - x)
                relative = change / abs(x) if x else (0.0 if change == 0 else math.inf)
                worst[metric][0] = max(worst[metric][0], relative)
                worst[metric][1] = max(worst[metric][1], change)
    return same, worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="folder for the run stores")
    parser.add_argument("--clone", action="store_true", help="also a fresh clone, venv and numba cache")
    args = parser.parse_args()
    out: Path = args.out.resolve()
    spacectl = Path(sys.executable).parent / "spacectl"
    _run(spacectl, SCENARIOS, out / "first", 2)
    _run(spacectl, SCENARIOS, out / "rerun", 2)
    _run(spacectl, SCENARIOS, out / "j1", 1, SINGLE_THREAD)
    _run(
        spacectl,
        SCENARIOS,
        out / "generic_cpu",
        2,
        {"NUMBA_CPU_NAME": "generic", "XDG_CACHE_HOME": str(out / "cache_generic")},
    )
    for name in ("ulp_initial", "ulp_inertia"):
        _run(spacectl, _perturbed(out, name), out / name, 2)
    variations = ["rerun", "j1", "generic_cpu", "ulp_initial", "ulp_inertia"]
    if args.clone:
        _run(_clone(out), SCENARIOS, out / "clone_runs", 2, {"XDG_CACHE_HOME": str(out / "cache_clone")})
        variations.append("clone_runs")
    first = _metrics(out / "first")
    print(f"{len(first)} runs; max relative / absolute change against {out / 'first'}")
    print(f"{'variation':<12} {'status+t+N':<10} " + " ".join(f"{m:>27}" for m in METRICS))
    for name in variations:
        same, worst = _compare(first, _metrics(out / name))
        cells = " ".join(f"{rel:>13.2e} /{change:>12.2e}" for rel, change in worst.values())
        print(f"{name:<12} {'same' if same else 'DIFFERENT':<10} {cells}")


if __name__ == "__main__":
    main()
