"""The batched loop (spacectl.sim.batch_loop) against the single one: the loop's time per run, each law on
Case C, alone and in batches of K runs (one compiled loop for all K); then payload_mc's sweep wall time with
its runs in batches (``run_sweep``'s default) and each alone.

Run by ``make bench``. Each figure is the median of ``--rounds`` rounds, the variants of a round measured
one after the other in one process (interleaved: a busy machine slows them alike), the loops compiled (or
loaded from numba's cache) before the first round. ``--duration`` shortens the runs (Case C's 10 s by
default); ``--samples N`` draws payload_mc's first N samples (default 8, i.e. 24 runs) for the sweep,
``--workers`` its process pool.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE_C = ROOT / "scenarios" / "paper" / "case_c.yaml"
PAYLOAD_MC = ROOT / "scenarios" / "sweeps" / "payload_mc.yaml"


def loop_times(duration: float | None, sizes: list[int], rounds: int) -> None:
    from spacectl.run.simulation import loop_inputs
    from spacectl.scenario.load import load_scenario
    from spacectl.sim.batch_loop import closed_loop_batch
    from spacectl.sim.loop import closed_loop

    overrides = {} if duration is None else {"simulation.duration": duration, "trajectory.duration": duration}
    scenario = load_scenario(CASE_C, overrides=overrides)
    print(f"loop time per run, Case C ({scenario.spec.simulation.duration:g} s), median of {rounds} rounds [ms]")
    print(f"{'law':<10}{'single':>10}" + "".join(f"{'K=' + str(k):>10}" for k in sizes))
    for controller in scenario.controllers:
        inputs = loop_inputs(scenario, controller)
        fields = {name: getattr(inputs, name) for name in inputs.__dataclass_fields__}
        closed_loop(**fields)
        closed_loop_batch([inputs, inputs])  # compiled or loaded
        times: dict[str, list[float]] = {"single": [], **{str(k): [] for k in sizes}}
        for _ in range(rounds):
            start = time.perf_counter()
            closed_loop(**fields)
            times["single"].append(time.perf_counter() - start)
            for k in sizes:
                start = time.perf_counter()
                closed_loop_batch([inputs] * k)
                times[str(k)].append((time.perf_counter() - start) / k)
        medians = [statistics.median(v) * 1e3 for v in times.values()]
        print(f"{controller:<10}" + "".join(f"{m:>10.1f}" for m in medians))


def sweep_times(samples: int, workers: int, rounds: int, batches: list[int]) -> None:
    from spacectl.run.execute import BATCH, run_sweep
    from spacectl.run.executors import ProcessExecutor
    from spacectl.run.expand import load_sweep

    with tempfile.TemporaryDirectory() as folder:
        text = PAYLOAD_MC.read_text().replace("samples: 200", f"samples: {samples}")
        text = text.replace("scenario: ../paper/case_c.yaml", f"scenario: {CASE_C}")
        path = Path(folder) / "payload_mc.yaml"
        path.write_text(text)
        sweep, _ = load_sweep(path)
        times: dict[int, list[float]] = {k: [] for k in dict.fromkeys([1, BATCH, *batches])}
        with ProcessExecutor(workers) as executor:
            run_sweep(sweep, Path(folder) / "warm", executor, batch=BATCH)  # every worker's loops loaded
            for r in range(rounds):
                for batch in times:
                    start = time.perf_counter()
                    run_sweep(sweep, Path(folder) / f"out{r}_{batch}", executor, batch=batch)
                    times[batch].append(time.perf_counter() - start)
        runs = samples * len(sweep.controllers)
        print(f"payload_mc, {runs} runs on {workers} workers, median of {rounds} rounds [s]")
        for batch, values in times.items():
            print(f"  batch {batch:>3}: {statistics.median(values):8.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="run length (s), Case C's by default")
    parser.add_argument("--sizes", default="1,4,8,16", help="batch sizes K, comma-separated")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--samples", type=int, default=8, help="payload_mc's first N draws for the sweep")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sweep-batches", default="", help="batch sizes of the sweep besides 1 and BATCH")
    args = parser.parse_args()
    loop_times(args.duration, [int(k) for k in args.sizes.split(",")], args.rounds)
    batches = [int(k) for k in args.sweep_batches.split(",") if k]
    sweep_times(args.samples, args.workers, args.rounds, batches)


if __name__ == "__main__":
    main()
