"""Kinematic trees in the model: parents, names and tips of a description, packed for the kernels, and the
Robot's per-tip API (tip_dofs, tip_jacobian, payloads by tip name)."""

from __future__ import annotations

import numpy as np
import pytest
from support.robots import random_state
from support.trees import gripper, random_inertial, random_pose

from spacectl import Robot
from spacectl.model.description import ArmDescription, Inertial, LinkDescription, RobotDescription, TipDescription
from spacectl.model.kinematics import configuration_rate
from spacectl.model.payload import RigidBody, combine
from spacectl.model.tree import pack


@pytest.fixture(scope="module")
def hand() -> Robot:
    return Robot(gripper())


def test_parents_names_and_tips_are_packed(hand):
    """Bodies: base 0; hand 1-4 (fingers 3 and 4 on the elbow 2); other 5-6 serial from the base."""
    m = hand.model
    assert m.parent.tolist() == [-1, 0, 1, 2, 2, 0, 5]
    assert m.joint_type.tolist() == [0, 0, 0, 0, 1, 0, 0]
    assert hand.dof_names[6:] == ("shoulder", "elbow", "left", "right", "other_j1", "other_j2")
    assert hand.tip_names == ("left_tip", "right_tip", "other")
    assert m.tip_body.tolist() == [3, 4, 6]
    arm = hand.description.arm("hand")
    np.testing.assert_array_equal(m.R_fix[1], (arm.mount @ arm.links[0].placement)[:3, :3])
    np.testing.assert_array_equal(m.p_fix[3], arm.links[2].placement[:3, 3])


def test_tip_dofs_are_the_joints_on_the_path(hand):
    assert hand.tip_dofs("left_tip").tolist() == [6, 7, 8]
    assert hand.tip_dofs("right_tip").tolist() == [6, 7, 9]
    assert hand.tip_dofs("other").tolist() == [10, 11]
    with pytest.raises(KeyError, match="no tip 'hand'"):
        hand.tip_dofs("hand")


def test_tip_jacobian_is_the_tips_velocity_and_zero_off_its_path(hand):
    """J dq is the tip point's velocity and the tip frame's angular velocity (differentiated kinematics); the
    columns of the other finger's and the other arm's joints are exactly zero."""
    rng = np.random.default_rng(3)
    q, dq = random_state(hand, rng)
    h = 1e-6
    rate = configuration_rate(hand.model.kind, q, dq)
    for name in hand.tip_names:
        J = hand.tip_jacobian(q, name)
        off = sorted(set(range(6, hand.nv)) - set(hand.tip_dofs(name).tolist()))
        assert np.all(J[:, off] == 0.0)
        (R1, p1), (R0, p0) = (hand.forward_kinematics(q + s * h * rate).tip(name) for s in (1, -1))
        np.testing.assert_allclose(J[:3] @ dq, (p1 - p0) / (2 * h), rtol=1e-6, atol=1e-7)
        W = (R1 - R0) / (2 * h) @ hand.forward_kinematics(q).tip(name)[0].T
        np.testing.assert_allclose(J[3:] @ dq, [W[2, 1], W[0, 2], W[1, 0]], rtol=1e-6, atol=1e-7)


def test_payloads_fold_into_the_tips_link(hand):
    """A payload on each finger goes into that finger's link; the old arm name still names a sole tip."""
    rng = np.random.default_rng(5)
    bodies = {n: RigidBody(b.mass, b.com, b.inertia) for n, b in ((n, random_inertial(rng)) for n in hand.tip_names)}
    held = hand.with_payloads(bodies)
    m = hand.model
    for k, name in enumerate(hand.tip_names):
        b = m.tip_body[k]
        want = combine(RigidBody(m.mass[b], m.com[b], m.inertia[b]), bodies[name].moved(m.tip_R[k], m.tip_p[k]))
        assert held.model.mass[b] == want.mass
        np.testing.assert_array_equal(held.model.com[b], want.com)
        np.testing.assert_allclose(held.model.inertia[b], want.inertia, rtol=1e-15, atol=0.0)  # made symmetric
    untouched = [b for b in range(m.n_bodies) if b not in m.tip_body]
    np.testing.assert_array_equal(held.model.mass[untouched], m.mass[untouched])


def test_two_payloads_on_one_link_are_both_held():
    links = (LinkDescription(np.eye(4), Inertial(1.0, np.zeros(3), np.eye(3))),)
    tips = (TipDescription("a", 0, random_pose(np.random.default_rng(1))), TipDescription("b", 0, np.eye(4)))
    base = Inertial(10.0, np.zeros(3), np.eye(3))
    robot = Robot(RobotDescription("two", "spatial", base, (ArmDescription("arm", np.eye(4), links, tips),)))
    held = robot.with_payloads({n: RigidBody(2.0, np.zeros(3), np.eye(3)) for n in ("a", "b")})
    assert held.model.mass[1] == 5.0


def test_the_old_serial_form_packs_as_before():
    """Links without parents or names and a 4 x 4 tip: a chain from the mount, ``<arm>_j<i>``, one tip named
    after the arm on the last link."""
    rng = np.random.default_rng(2)
    links = tuple(LinkDescription(random_pose(rng), random_inertial(rng)) for _ in range(3))
    tip = random_pose(rng)
    arm = ArmDescription("arm", np.eye(4), links, tip)
    assert arm.parents == (-1, 0, 1) and arm.joint_names == ("arm_j1", "arm_j2", "arm_j3")
    np.testing.assert_array_equal(arm.tip, tip)
    assert arm.tips[0].name == "arm" and arm.tips[0].link == 2
    model = pack(RobotDescription("r", "spatial", Inertial(9.0, np.zeros(3), np.eye(3)), (arm,)))
    assert model.parent.tolist() == [-1, 0, 1, 2]


def _robot(*arms: ArmDescription, kind: str = "spatial") -> RobotDescription:
    return RobotDescription("r", kind, Inertial(9.0, np.zeros(3), np.eye(3)), arms)


def _link(**kw) -> LinkDescription:
    return LinkDescription(np.eye(4), Inertial(1.0, np.zeros(3), np.eye(3)), **kw)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: ArmDescription("a", np.eye(4), (_link(), _link(parent=1)), np.eye(4)), "not listed before it"),
        (lambda: ArmDescription("a", np.eye(4), (_link(),), (TipDescription("t", 1, np.eye(4)),)), "on link 1"),
        (lambda: _link(parent=-2), "parent is an index"),
        (lambda: _link(name="a.b"), "joint name must match"),
        (lambda: _robot(ArmDescription("a", np.eye(4), (_link(name="j"), _link(name="j")), np.eye(4))), "'j'"),
        (lambda: _robot(ArmDescription("a", np.eye(4), (_link(name="b_j1"),), np.eye(4)),
                        ArmDescription("b", np.eye(4), (_link(),), np.eye(4))), "joint names must be unique"),
        (lambda: _robot(ArmDescription("a", np.eye(4), (_link(),), (TipDescription("b", 0, np.eye(4)),)),
                        ArmDescription("b", np.eye(4), (_link(),), np.eye(4))), "tip names must be unique"),
        (lambda: _robot(ArmDescription("a", np.eye(4), (_link(),), (TipDescription("b", 0, np.eye(4)),
                                                                    TipDescription("x", 0, np.eye(4)))),
                        ArmDescription("b", np.eye(4), (_link(),), (TipDescription("y", 0, np.eye(4)),))),
         "named after another arm"),
        (lambda: _robot(ArmDescription("a", np.eye(4), (_link(name="base_qw"),), np.eye(4))), "base's coordinates"),
    ],
)  # fmt: skip
def test_bad_trees_are_refused(make, message):
    with pytest.raises(ValueError, match=message):
        make()
