"""The structure-of-arrays loop (spacectl.sim.planar_batch_loop) and its kernel (spacectl.model.planar_batch):
K runs of a planar robot stepped in lockstep, the run index innermost, give each run what the single loop
(spacectl.sim.loop.closed_loop) gives it, bit for bit: every series, the signals, the status, diverged_at, the
reason and the momentum residual. Every built-in law, on Case C with its Eq. 42 disturbances, drawn payloads
(a plant per run), disturbance tables that differ between runs (amplitudes, seeded noise), a delayed
reference, two RK4 substeps per period, sgn switching, and runs that leave their error bound mid-batch; and
the batched H and C against the scalar planar kernel on random branched trees with prismatic joints."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from support.robots import ROBOTS, random_state
from support.trees import random_planar_tree
from test_batch_loop import CASE_C, HARDWARE, assert_same

from spacectl import Robot, load_robot
from spacectl.model import dynamics
from spacectl.model.batch_dynamics import stack
from spacectl.model.planar_batch import planar_batch_work, planar_terms_batch
from spacectl.model.tree import make_workspace, model_ref
from spacectl.run.simulation import loop_inputs, simulate, simulate_batch
from spacectl.scenario.load import load_scenario
from spacectl.sim.batch_loop import batchable
from spacectl.sim.loop import Prepared
from spacectl.sim.planar_batch_loop import soa_group, soa_inputs

SHORT = {"simulation.duration": 0.25}
NOISE = {"std": 0.5, "dt": 0.01}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_planar_h_and_c_are_the_scalar_kernels_bit_for_bit(seed: int) -> None:
    """Seven samples, each its own masses, CoMs and inertias and state, of the paper's robot and of a random
    branched planar tree with prismatic joints: H and C of each sample are the scalar planar kernel's."""
    rng = np.random.default_rng(seed)
    robots = [load_robot(ROBOTS / "paper_dual_arm.yaml"), Robot(random_planar_tree(rng, arms=3, links=4))]
    for robot in robots:
        base = robot.model
        models = [
            base._replace(
                mass=base.mass * rng.uniform(0.5, 2.0, base.mass.shape),
                com=base.com + rng.normal(scale=0.05, size=base.com.shape),
                inertia=base.inertia * rng.uniform(0.5, 2.0),
            )
            for _ in range(7)
        ]
        work = planar_batch_work(base.parent.shape[0], len(models))
        states = [random_state(robot, rng, speed=3.0) for _ in models]
        q = np.ascontiguousarray(np.stack([s[0] for s in states], axis=-1))
        v = np.ascontiguousarray(np.stack([s[1] for s in states], axis=-1))
        planar_terms_batch(stack(models), work, q, v, True)
        for k, model in enumerate(models):
            ref = model_ref(model)
            H, C = dynamics.mass_matrix_and_bias(ref, make_workspace(model, ref)[0], states[k][0], states[k][1])
            assert np.array_equal(work.H[:, :, k], H) and np.array_equal(work.C[:, k], C)
            assert not np.array_equal(work.H[:, :, k], work.H[:, :, (k + 1) % len(models)])


def variants(extra: dict | None = None, noise: bool = False) -> list:
    """Case C short: as it is, two drawn payloads, a disturbance amplitude of its own and a run held to an error
    bound it leaves; ``noise``: each with seeded noise on the joints' disturbance, each its own seed."""
    o = {**SHORT, **(extra or {})}
    runs = [
        o,
        {**o, "payload.arm1.plant.mass": 4.5, "payload.arm2.plant.mass": 0.5},
        {**o, "payload.arm1.plant.mass": 1.0e-3},
        {**o, "disturbances.0.sines.0.amplitude": 0.9},
        {**o, "simulation.max_error": 2e-7},
    ]
    if noise:
        runs = [{**r, "disturbances.1.noise": {**NOISE, "seed": i}} for i, r in enumerate(runs)]
    return [load_scenario(CASE_C, overrides=r) for r in runs]


def check(scenarios: list, controller: str) -> list:
    """The runs batched (by the structure-of-arrays loop: asserted) against each alone, bit for bit."""
    assert soa_group([Prepared(loop_inputs(s, controller), True) for s in scenarios])
    batched = simulate_batch([(s, controller) for s in scenarios])
    singles = [simulate(s, controller) for s in scenarios]
    for b, s in zip(batched, singles, strict=True):
        assert_same(b, s)
    return singles


@pytest.mark.parametrize("noise", [False, True])
@pytest.mark.parametrize("controller", ["ctc", "ctc_smc", "tde_smc"])
def test_every_builtin_law_in_the_soa_loop_is_the_single_loop_bit_for_bit(controller: str, noise: bool) -> None:
    singles = check(variants(noise=noise), controller)
    statuses = [r.status for r in singles]
    assert statuses[-1] == "diverged" and statuses.count("ok") == len(statuses) - 1
    assert 0.0 < singles[-1].diverged_at < 0.25
    assert not np.array_equal(singles[0].q, singles[1].q)  # the plants differ
    assert not np.array_equal(singles[0].F, singles[3].F)  # so do the amplitudes


@pytest.mark.parametrize("controller", ["ctc", "tde_smc"])
def test_a_delayed_reference_and_two_substeps_in_the_soa_loop_are_the_single_loop(controller: str) -> None:
    check(variants({"trajectory.reference_latency": 0.002, "simulation.substeps": 2})[:4], controller)


def test_sgn_switching_in_the_soa_loop_is_the_single_loop() -> None:
    check(variants({"controllers.tde_smc.switching": "sgn"})[:3], "tde_smc")


def test_what_the_soa_loop_takes_and_what_it_leaves() -> None:
    """Sensors or actuators, a plain-Python law or disturbance tables of different structures leave the
    structure-of-arrays loop: such runs are not batched (a sweep makes them alone), and a batch asked for
    explicitly gives the same results by the other loop."""
    case = load_scenario(CASE_C, overrides=SHORT)
    assert soa_inputs(loop_inputs(case, "tde_smc")) and batchable(loop_inputs(case, "tde_smc"))
    hardware = loop_inputs(load_scenario(HARDWARE, overrides=SHORT), "tde_smc")
    assert not soa_inputs(hardware) and not batchable(hardware)
    plain = dataclasses.replace(case.controllers["tde_smc"], law=case.controllers["tde_smc"].law.py_func)
    assert not soa_inputs(dataclasses.replace(loop_inputs(case, "tde_smc"), controller=plain))
    fewer = load_scenario(CASE_C, overrides={**SHORT, "disturbances": [{"dofs": ["base_x"], "constant": 0.1}]})
    runs = [Prepared(loop_inputs(s, "tde_smc"), True) for s in (case, fewer)]
    assert all(soa_inputs(r.inputs) for r in runs) and not soa_group(runs)
    for b, s in zip(
        simulate_batch([(case, "tde_smc"), (fewer, "tde_smc")]),
        [simulate(case, "tde_smc"), simulate(fewer, "tde_smc")],
        strict=True,
    ):
        assert_same(b, s)


def test_runs_measured_and_not_kept_record_t_e_and_f_alone_the_same_numbers() -> None:
    """states=False (a sweep's runs of its dataset alone): t, e, F, the status and the indicators are the full
    record's, bit for bit; q, dq, q_d, dq_d and the signals have no rows."""
    from spacectl.sim.metrics import metrics

    scenarios = variants()
    full = simulate_batch([(s, "ctc_smc") for s in scenarios])
    lean = simulate_batch([(s, "ctc_smc") for s in scenarios], states=False)
    for a, b in zip(lean, full, strict=True):
        for name in ("t", "e", "F", "momentum_residual"):
            assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
        assert (a.status, a.diverged_at, a.reason) == (b.status, b.diverged_at, b.reason)
        assert a.q.shape == (0, b.q.shape[1]) and all(s.values.shape[0] == 0 for s in a.signals)
        assert metrics(a) == metrics(b)
