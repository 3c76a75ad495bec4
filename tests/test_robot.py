"""The Robot facade's calling contract: results are the caller's own arrays, inputs are checked before the
compiled kernels (which do not check bounds) read them."""

from __future__ import annotations

import numpy as np
import pytest
from support.robots import random_state


def test_results_are_the_callers_own_arrays(any_robot):
    """Each H, C and ddq is a fresh array: writing into one, or calling again, leaves the others as they were."""
    rng = np.random.default_rng(3)
    q, dq = random_state(any_robot, rng)
    F = rng.normal(size=any_robot.nv)
    for call in (
        lambda: any_robot.mass_matrix(q),
        lambda: any_robot.bias_forces(q, dq),
        lambda: any_robot.forward_dynamics(q, dq, F),
    ):
        first = call()
        kept = first.copy()
        second = call()
        assert not np.shares_memory(first, second)
        second[...] = np.nan
        q2, dq2 = random_state(any_robot, rng)
        any_robot.mass_matrix(q2), any_robot.bias_forces(q2, dq2)
        np.testing.assert_array_equal(first, kept)
        np.testing.assert_array_equal(call(), kept)


def test_inputs_of_other_types_give_the_same_numbers(any_robot):
    """A list, a strided view or a float32 copy is converted, not misread (the kernels are typed for float64)."""
    q, dq = random_state(any_robot, np.random.default_rng(4))
    H, C = any_robot.mass_matrix(q), any_robot.bias_forces(q, dq)
    np.testing.assert_array_equal(any_robot.mass_matrix(list(q)), H)
    strided = np.repeat(q, 2)[::2]
    assert not strided.flags.c_contiguous
    np.testing.assert_array_equal(any_robot.mass_matrix(strided), H)
    np.testing.assert_array_equal(any_robot.bias_forces(q.tolist(), np.repeat(dq, 2)[::2]), C)
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(any_robot.mass_matrix(q32), any_robot.mass_matrix(q32.astype(np.float64)))


@pytest.mark.parametrize("bad", ["short", "long", "matrix", "scalar"])
def test_wrong_shapes_are_refused_before_the_kernels_read_them(any_robot, bad):
    q, dq = random_state(any_robot, np.random.default_rng(5))
    wrong = {"short": q[:-1], "long": np.append(q, 0.0), "matrix": q[None, :], "scalar": np.float64(q[0])}[bad]
    with pytest.raises(ValueError, match=f"length {any_robot.nq}"):
        any_robot.mass_matrix(wrong)
    with pytest.raises(ValueError, match=f"length {any_robot.nv}"):
        any_robot.bias_forces(q, dq[:-1])
    with pytest.raises(ValueError, match=f"length {any_robot.nv}"):
        any_robot.forward_dynamics(q, dq, np.zeros(any_robot.nv + 1))
