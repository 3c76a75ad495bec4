"""The batched dynamics kernels (spacectl.model.batch_dynamics) give each sample, bit for bit, what the scalar
kernels give for that sample's Model: H, C and q'' on the shipped robots and random trees (branched,
prismatic, planar and spatial), for batch sizes with and without a remainder of the vector width; a sample
whose H has no Cholesky factor flagged alone; inactive samples unable to change the active ones; a batch
of another structure refused."""

from __future__ import annotations

import re

import llvmlite.binding as llvm
import numpy as np
import pytest
from numba import njit
from support.robots import ROBOTS, random_state
from support.trees import gripper, random_tree

from spacectl import Robot, load_robot
from spacectl.model import draws, dynamics
from spacectl.model.batch_dynamics import (
    body_state_batch,
    cholesky_solve_batch,
    crba_batch,
    forward_dynamics_batch,
    make_batch_data,
    make_batch_workspace,
    mass_matrix_and_bias_batch,
    put_sample,
    rnea_bias_batch,
    stack,
)
from spacectl.model.tree import NOT_POSITIVE_DEFINITE, Model, make_workspace, model_ref

SIZES = (1, 3, 4, 8, 17)


def _robots() -> dict[str, Robot]:
    robots = {name: load_robot(ROBOTS / f"{name}.yaml") for name in ("paper_dual_arm", "spatial_three_arm")}
    robots["servicer_ur5_panda"] = load_robot(ROBOTS / "servicer_ur5_panda.yaml")
    robots["gripper"] = Robot(gripper())
    for seed, kind in ((1, "spatial"), (2, "planar"), (3, "spatial")):
        robots[f"tree_{kind}_{seed}"] = Robot(random_tree(np.random.default_rng(seed), kind=kind, arms=2, links=4))
    return robots


ROBOT_SET = _robots()


def drawn(model: Model, rng: np.random.Generator) -> Model:
    """The model with every body's mass, CoM and inertia drawn anew, wider than a payload draw."""
    return draws.drawn(model, rng, mass=0.5, com=0.05, inertia=0.2)


def batch_inputs(robot: Robot, K: int, rng: np.random.Generator):
    """(K Models, q (nq, K), v (nv, K), F (nv, K)) at random states and parameters."""
    models = [drawn(robot.model, rng) for _ in range(K)]
    states = [random_state(robot, rng) for _ in range(K)]
    q = np.ascontiguousarray(np.stack([s[0] for s in states], axis=-1))
    v = np.ascontiguousarray(np.stack([s[1] for s in states], axis=-1))
    return models, q, v, np.ascontiguousarray(10.0 * rng.normal(size=v.shape))


def scalar_results(model: Model, q: np.ndarray, v: np.ndarray, F: np.ndarray):
    """(H, C, ddq, failed) of the scalar kernels for one sample."""
    ref = model_ref(model)
    data, arrays = make_workspace(model, ref)
    H, C = (x.copy() for x in dynamics.mass_matrix_and_bias(ref, data, q.copy(), v.copy()))
    ddq = dynamics.forward_dynamics(ref, data, q.copy(), v.copy(), F.copy()).copy()
    return H, C, ddq, arrays["status"][0] == NOT_POSITIVE_DEFINITE


def batched(models, q, v, F, active=None):
    """(H, C, ddq, status) of the batched kernels (copies)."""
    bmodel = stack(models)
    bdata, arrays = make_batch_workspace(bmodel)
    active = np.ones(len(models), dtype=np.bool_) if active is None else active
    H, C = (x.copy() for x in mass_matrix_and_bias_batch(bmodel, bdata, q, v, active))
    ddq = forward_dynamics_batch(bmodel, bdata, q, v, F, active).copy()
    return H, C, ddq, arrays["status"].copy()


@pytest.mark.parametrize("K", SIZES)
@pytest.mark.parametrize("name", sorted(ROBOT_SET))
def test_each_sample_is_the_scalar_kernels_bit_for_bit(name, K):
    robot = ROBOT_SET[name]
    rng = np.random.default_rng(K)
    models, q, v, F = batch_inputs(robot, K, rng)
    H, C, ddq, status = batched(models, q, v, F)
    assert H.shape == (robot.nv, robot.nv, K) and C.shape == ddq.shape == (robot.nv, K)
    for k, model in enumerate(models):
        Hs, Cs, dds, failed = scalar_results(model, q[:, k], v[:, k], F[:, k])
        assert not failed and status[k] == 0
        assert np.array_equal(H[:, :, k], Hs), k
        assert np.array_equal(C[:, k], Cs), k
        assert np.array_equal(ddq[:, k], dds), k


def test_a_sample_without_a_cholesky_factor_is_flagged_alone():
    robot = ROBOT_SET["paper_dual_arm"]
    rng = np.random.default_rng(4)
    models, q, v, F = batch_inputs(robot, 6, rng)
    bad = robot.with_links({("arm1", 3): {"mass": -200.0}}).model
    models[2] = bad
    models[4] = bad
    active = np.ones(6, dtype=np.bool_)
    active[4] = False  # an inactive sample's failure is not reported
    _, _, ddq, status = batched(models, q, v, F, active)
    assert status.tolist() == [0, 0, NOT_POSITIVE_DEFINITE, 0, 0, 0]
    for k, model in enumerate(models):
        _, _, dds, failed = scalar_results(model, q[:, k], v[:, k], F[:, k])
        assert failed == (k in (2, 4))
        assert np.array_equal(ddq[:, k], dds, equal_nan=True), k
    assert np.isnan(ddq[:, 2]).all() and np.isfinite(np.delete(ddq, [2, 4], axis=1)).all()


def test_inactive_samples_leave_the_active_ones_unchanged():
    """An inactive sample holding a diverged state (NaN, inf) changes nothing in the others, and no status."""
    robot = ROBOT_SET["tree_spatial_1"]
    rng = np.random.default_rng(5)
    models, q, v, F = batch_inputs(robot, 9, rng)
    active = np.ones(9, dtype=np.bool_)
    H0, C0, ddq0, _ = batched(models, q, v, F, active)
    active[[1, 5, 8]] = False
    q[:, 1], v[:, 5], F[:, 8] = np.nan, np.inf, -np.inf
    q[3, 8] = 0.0  # a zero quaternion
    H, C, ddq, status = batched(models, q, v, F, active)
    keep = np.flatnonzero(active)
    assert np.array_equal(H[:, :, keep], H0[:, :, keep]) and np.array_equal(C[:, keep], C0[:, keep])
    assert np.array_equal(ddq[:, keep], ddq0[:, keep]) and not status.any()


def test_the_workspace_is_reused_and_a_sample_replaced():
    """Two calls on one workspace give what fresh workspaces give; put_sample changes one sample's plant."""
    robot = ROBOT_SET["gripper"]
    rng = np.random.default_rng(6)
    models, q, v, F = batch_inputs(robot, 5, rng)
    bmodel = stack(models)
    bdata = make_batch_data(bmodel, 5)
    active = np.ones(5, dtype=np.bool_)
    forward_dynamics_batch(bmodel, bdata, q[:, ::-1].copy(), v, F, active)
    other = drawn(robot.model, rng)
    put_sample(bmodel, 3, other)
    models[3] = other
    ddq = forward_dynamics_batch(bmodel, bdata, q, v, F, active).copy()
    assert np.array_equal(ddq, batched(models, q, v, F)[2])
    assert np.array_equal(ddq[:, 3], scalar_results(other, q[:, 3], v[:, 3], F[:, 3])[2])


def _moved(model: Model, field: str) -> Model:
    value = np.array(getattr(model, field))
    if field == "parent":
        value[-1] = 0 if value[-1] != 0 else 1
    elif field == "joint_type":
        value[-1] = 1 - value[-1]
    else:
        value.flat[-1] += 1e-12
    return model._replace(**{field: value})


@pytest.mark.parametrize("field", ["parent", "joint_type", "axis", "R_fix", "p_fix"])
def test_a_batch_of_two_structures_is_refused(field):
    model = ROBOT_SET["gripper"].model
    with pytest.raises(ValueError, match=f"sample 1: its Model's {field} differs"):
        stack([model, _moved(model, field)])
    bmodel = stack([model, model])
    with pytest.raises(ValueError, match=f"sample 1: its Model's {field} differs"):
        put_sample(bmodel, 1, _moved(model, field))


def test_a_batch_of_planar_and_spatial_or_of_nothing_is_refused():
    model = ROBOT_SET["tree_planar_2"].model
    with pytest.raises(ValueError, match="kind differs"):
        stack([model, model._replace(kind=1 - model.kind)])
    with pytest.raises(ValueError, match="at least one"):
        stack([])
    with pytest.raises(ValueError, match="a workspace of 3 samples for a batch of 2"):
        make_batch_data(stack([model, model]), 3)


def _fresh_asm(kernel, *args) -> str:
    """The machine code of ``kernel`` compiled anew (numba inspects no code loaded from its cache)."""
    fresh = njit(error_model="numpy")(kernel.py_func)
    fresh(*args)
    return fresh.inspect_asm(fresh.signatures[0])


@pytest.mark.skipif(not llvm.get_host_cpu_features().get("avx2", False), reason="the host has no AVX2")
def test_the_sample_loops_are_vectorised_without_fused_multiply_adds():
    """Four samples per instruction (ymm), and no FMA, which would round otherwise than the scalar kernels."""
    robot = ROBOT_SET["paper_dual_arm"]
    models, q, v, _ = batch_inputs(robot, 8, np.random.default_rng(7))
    bmodel = stack(models)
    bdata, arrays = make_batch_workspace(bmodel)
    body_state_batch(bmodel, bdata, q)
    H, C = crba_batch(bmodel, bdata), rnea_bias_batch(bmodel, bdata, v)
    for asm in (
        _fresh_asm(rnea_bias_batch, bmodel, bdata, v),
        _fresh_asm(cholesky_solve_batch, H, C, arrays["L"], arrays["inv"], arrays["ok"], arrays["ddq"]),
    ):
        assert re.search(r"vmulpd\s+[^\n]*ymm", asm) and re.search(r"v(add|sub)pd\s+[^\n]*ymm", asm)
        assert not re.search(r"vfn?m(add|sub)", asm)
