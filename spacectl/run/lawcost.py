"""``spacectl bench-law``'s measurement: the cost of each control law of a scenario, beside its accuracy.

Each controller is run once in closed loop on the scenario's plant (:func:`spacectl.simulate`); the states
its law received along the reference are then replayed to the law alone in compiled code
(:func:`spacectl.sim.lawcost.time_law`) and to the plant alone (:func:`~spacectl.sim.lawcost.time_plant`),
and the run's own wall time per sample gives the whole loop step. The paper claims its TDE-SMC (Eqs. 36-40)
is "simpler and more efficient" than the model-based CTC (Eq. 25) and CTC-SMC (Eqs. 29-35): these are the
numbers that claim is judged on. The RMS error (Eq. 43) comes from a stored run when a store is given.
"""

from __future__ import annotations

import math
import os
import platform
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..scenario.resolve import Scenario
    from ..sim.lawcost import Timing

__all__ = ["FORMAT", "LawCost", "bench_law", "cost_document", "stored_accuracy"]

FORMAT = "spacectl-bench-law"
"""The ``format`` of a bench-law JSON document (version 1)."""


@dataclass(frozen=True)
class LawCost:
    """One controller's figures: the law's ns per call and the plant's ns per sample (each a
    :class:`~spacectl.sim.lawcost.Timing`), the closed loop's ns per sample from its run."""

    controller: str
    type: str
    period: float
    substeps: int
    compiled: bool
    samples: int
    status: str
    law: Timing
    plant: Timing
    loop_ns: float

    @property
    def calls_per_second(self) -> float:
        return 1e9 / self.law.median if self.law.median > 0.0 else math.inf

    @property
    def law_share(self) -> float:
        """The law's share of a whole loop step (law ns per call over the loop's ns per sample)."""
        return self.law.median / self.loop_ns if self.loop_ns > 0.0 else math.nan


def bench_law(
    scenario: Scenario, controllers: Sequence[str] = (), calls: int = 20_000, repeats: int = 7
) -> list[LawCost]:
    """The cost of each of the scenario's controllers (or of ``controllers``, in that order); KeyError for a
    name the scenario does not have."""
    from numba.extending import is_jitted

    from ..control.signals import without_signals
    from ..model.tree import make_data, make_workspace
    from ..sim.lawcost import law_states, time_law, time_plant
    from .simulation import simulate

    names = list(controllers) or list(scenario.controllers)
    if unknown := [n for n in names if n not in scenario.controllers]:
        known = ", ".join(scenario.controllers)
        raise KeyError(f"scenario {scenario.name!r} has no controller {unknown[0]!r} (it has: {known})")
    sim, nominal, plant = scenario.spec.simulation, scenario.robot, scenario.plant
    latency = scenario.spec.trajectory.reference_latency
    out = []
    for name in names:
        controller = scenario.controllers[name]
        run = simulate(scenario, name)
        states = law_states(run, nominal.model.kind, scenario.reference, latency)
        compiled = is_jitted(controller.law)  # else the loop and the drivers run it uncompiled
        model = nominal.kernel_model if compiled else nominal.model
        nominal_data = make_data(nominal.model, nominal.kernel_model)
        called = controller.law if controller.signals else without_signals(controller.law)  # the loop's call
        law = time_law(called, controller.params, controller.new_memory(), model, nominal_data,
                       controller.period, states, calls, repeats)  # fmt: skip
        plant_data = make_workspace(plant.model, plant.kernel_model)[0]
        substeps = sim.substeps_for(controller.period)
        plant_cost = time_plant(plant.kernel_model, plant_data, scenario.disturbance, controller.period, substeps,
                                states, calls, repeats)  # fmt: skip
        loop_ns = run.wall_time * 1e9 / max(1, run.t.size)
        out.append(LawCost(name, controller.type, controller.period, substeps, compiled, states.samples,
                           str(run.status), law, plant_cost, loop_ns))  # fmt: skip
    return out


def stored_accuracy(store: str | os.PathLike[str], scenario: Scenario) -> dict[str, dict[str, Any]]:
    """By controller, the RMS error (Eq. 43) of the scenario's runs in the store: the largest over the DOFs
    (m or rad), its DOF, the run's place and whether it was stored from this very scenario (same
    ``scenario_sha256``); runs not ok have none."""
    from ..store.provenance import scenario_digest
    from ..store.runs import find_runs

    digest = scenario_digest(scenario.document) if scenario.document is not None else None
    out: dict[str, dict[str, Any]] = {}
    for stored in find_runs(store, skip_broken=True):
        metrics = stored.metrics
        if metrics.get("scenario") != scenario.name or metrics.get("controller") not in scenario.controllers:
            continue
        errors = metrics.get("rms_error") or {}
        dof = max(errors, key=errors.__getitem__) if errors else None
        out[metrics["controller"]] = {
            "max_rms_error": errors[dof] if dof else None,
            "dof": dof,
            "status": metrics.get("status"),
            "run": str(stored.path),
            "same_scenario": digest is not None and stored.provenance.get("scenario_sha256") == digest,
        }
    return out


def cost_document(
    scenario: Scenario, costs: Sequence[LawCost], accuracy: dict[str, dict[str, Any]] | None = None
) -> dict:
    """The bench-law JSON document: the machine and its load beside the figures (ns per call, calls per
    second, the plant's and the loop's ns per sample, the law's share), and the accuracy where known."""
    from .._version import __version__
    from ..store.provenance import process_facts, scenario_digest

    _, versions, where = process_facts()
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    rows = []
    for c in costs:
        rows.append({
            "controller": c.controller, "type": c.type, "period": c.period, "substeps": c.substeps,
            "compiled": c.compiled, "samples": c.samples, "run_status": c.status,
            "law": c.law.as_dict(), "calls_per_s": c.calls_per_second, "plant_per_sample": c.plant.as_dict(),
            "loop_ns_per_sample": c.loop_ns, "law_share": c.law_share,
            "accuracy": (accuracy or {}).get(c.controller),
        })  # fmt: skip
    return {
        "format": FORMAT,
        "version": 1,
        "scenario": scenario.name,
        "scenario_sha256": scenario_digest(scenario.document) if scenario.document is not None else None,
        "source": str(scenario.source) if scenario.source else None,
        "spacectl_version": __version__,
        "versions": versions,
        "platform": where,
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": list(load) if load else None,
        "controllers": rows,
    }


COLUMNS = ("controller", "type", "period", "law ns/call", "spread", "calls/s", "plant ns/sample", "loop ns/sample",
           "law share", "max RMS error")  # fmt: skip
"""The columns of the cost table (:func:`cost_rows`)."""


def _g(x: float | None, digits: int = 3) -> str:
    return "" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def cost_rows(doc: dict) -> list[tuple[str, ...]]:
    """One row of :data:`COLUMNS` per controller of a bench-law document: the law's median ns per call and
    its spread (least to greatest over the repeats), the plant's and the whole loop's ns per sample, the
    law's share of the loop, and the stored run's largest RMS error (Eq. 43) with its DOF where known."""
    rows = []
    for c in doc["controllers"]:
        law, plant, acc = c["law"], c["plant_per_sample"], c.get("accuracy") or {}
        error = acc.get("max_rms_error")
        rms = "" if error is None else f"{error:.3e} ({acc['dof']})" + ("" if acc.get("same_scenario") else " *")
        rows.append((
            c["controller"], c["type"], f"{c['period'] * 1e3:g} ms", f"{law['median_ns']:.0f}",
            f"{law['min_ns']:.0f}-{law['max_ns']:.0f}", _g(c["calls_per_s"]), f"{plant['median_ns']:.0f}",
            f"{c['loop_ns_per_sample']:.0f}", f"{100 * c['law_share']:.1f} %" if math.isfinite(c["law_share"]) else "",
            rms,
        ))  # fmt: skip
    return rows


def cost_markdown(doc: dict) -> str:
    """The cost table as Markdown, with a line that says what was measured and on what."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "|".join("---" for _ in COLUMNS) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in cost_rows(doc)]
    return "\n".join([*lines, "", cost_note(doc)])


def cost_note(doc: dict) -> str:
    """What the figures are and the machine they were taken on (its load average included)."""
    first = doc["controllers"][0]["law"] if doc["controllers"] else {"calls": 0, "repeats": 0}
    load = doc.get("load_average")
    loaded = f", load average {load[0]:.2f} at the start" if load else ""
    stored = any((c.get("accuracy") or {}).get("same_scenario") is False for c in doc["controllers"])
    return (
        f"Scenario {doc['scenario']}: each law's evaluation time per call in compiled code, {first['calls']} calls "
        f"over the states of its own closed-loop run, median over {first['repeats']} repeats (spread: least-greatest), "
        "the empty loop's cost taken off; the plant's time per sample (its RK4 substeps with F held) and the whole "
        f"loop's step from the run. spacectl {doc['spacectl_version']}, "
        f"{doc.get('machine')}, {doc.get('cpus')} CPUs{loaded}."
        + (" *: the stored run was made from another version of the scenario." if stored else "")
    )
