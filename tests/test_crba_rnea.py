"""The CRBA and the spatial RNEA against the paper's own formulation (tests/support/oracle_dynamics.py) on the
robot files and on random branched trees; joint types and axes through the robot file; a mass matrix that is
not positive definite reported as such."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.oracle_dynamics import oracle_bias_forces, oracle_mass_matrix

import spacectl
from spacectl import load_robot
from spacectl.files.errors import SpacectlFileError
from spacectl.model.dynamics import bias_forces, mass_matrix
from spacectl.model.robot import NotPositiveDefiniteError
from spacectl.model.spatial import rot_rpy
from spacectl.model.tree import PLANAR, PRISMATIC, REVOLUTE, SPATIAL, Model, make_data, model_ref, velocity_index

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ROOT / "scenarios" / "robots"
JOINT_ROBOTS = ROOT / "tests" / "data" / "robots"


def _state(rng: np.random.Generator, model: Model) -> tuple[np.ndarray, np.ndarray]:
    nv = model.v_index.shape[0]
    q = rng.uniform(-np.pi, np.pi, nv + (0 if model.kind == PLANAR else 1))
    if model.kind != PLANAR:
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[:3] = rng.normal(size=3)
    return q, rng.normal(size=nv)


def _assert_close(actual: np.ndarray, expected: np.ndarray) -> None:
    np.testing.assert_allclose(actual, expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def _random_inertia(rng: np.random.Generator) -> np.ndarray:
    """A physical inertia: principal moments from three positive masses' second moments, turned."""
    s = rng.uniform(0.01, 0.2, 3)
    moments = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    R = rot_rpy(*rng.uniform(-np.pi, np.pi, 3))
    return R @ np.diag(moments) @ R.T


def random_tree(rng: np.random.Generator, kind: int, nb: int, prismatic: bool = False) -> Model:
    """A branched tree of nb bodies (parent[b] drawn among the bodies before b), random placements and unit axes;
    planar: joints about z (sliding in the plane if prismatic), placements turning about z only."""
    parent = np.array([-1] + [int(rng.integers(0, b)) for b in range(1, nb)], dtype=np.int64)
    R_fix, axis = np.empty((nb, 3, 3)), np.empty((nb, 3))
    joint_type = np.full(nb, REVOLUTE, dtype=np.int64)
    for b in range(nb):
        if kind == PLANAR:
            R_fix[b] = rot_rpy(0.0, 0.0, rng.uniform(-np.pi, np.pi))
            axis[b] = [0.0, 0.0, 1.0]
        else:
            R_fix[b] = rot_rpy(*rng.uniform(-np.pi, np.pi, 3))
            a = rng.normal(size=3)
            axis[b] = a / np.linalg.norm(a)
        if prismatic and b > 0 and rng.random() < 0.4:
            joint_type[b] = PRISMATIC
            if kind == PLANAR:
                a = np.array([*rng.normal(size=2), 0.0])
                axis[b] = a / np.linalg.norm(a)
    p_fix = rng.normal(scale=0.5, size=(nb, 3))
    com = rng.normal(scale=0.2, size=(nb, 3))
    if kind == PLANAR:
        p_fix[:, 2] = com[:, 2] = 0.0
    com[0] = 0.0
    tips = np.array([nb - 1], dtype=np.int64)
    return Model(
        kind=kind,
        parent=parent,
        R_fix=np.ascontiguousarray(R_fix),
        p_fix=p_fix,
        joint_type=joint_type,
        axis=axis,
        mass=rng.uniform(0.5, 20.0, nb),
        com=com,
        inertia=np.array([_random_inertia(rng) for _ in range(nb)]),
        tip_body=tips,
        tip_R=np.eye(3)[None].copy(),
        tip_p=np.zeros((1, 3)),
        v_index=velocity_index(kind, nb - 1),
    )


@pytest.mark.parametrize("name", ["paper_dual_arm", "spatial_three_arm"])
def test_crba_and_rnea_equal_the_paper_formulation_on_the_robot_files(name):
    robot = load_robot(ROBOTS / f"{name}.yaml")
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, v = _state(rng, robot.model)
        _assert_close(robot.mass_matrix(q), oracle_mass_matrix(robot.model, q))
        _assert_close(robot.bias_forces(q, v), oracle_bias_forces(robot.model, q, v))


@pytest.mark.parametrize("kind", [PLANAR, SPATIAL])
def test_crba_and_rnea_equal_the_paper_formulation_on_random_trees(kind):
    rng = np.random.default_rng(6 + kind)
    for nb in (2, 5, 12):
        model = random_tree(rng, kind, nb)
        assert len(set(model.parent[1:].tolist())) < nb - 1 or nb == 2  # branched: some body has two children
        ref, data = model_ref(model), make_data(model)
        for _ in range(5):
            q, v = _state(rng, model)
            _assert_close(mass_matrix(ref, data, q).copy(), oracle_mass_matrix(model, q))
            _assert_close(bias_forces(ref, data, q, v).copy(), oracle_bias_forces(model, q, v))


@pytest.mark.parametrize("kind", [PLANAR, SPATIAL])
def test_rnea_is_christoffel_consistent_with_the_crba_with_prismatic_joints(kind):
    """C_i = sum_jk (dH_ij/dq_k - 1/2 dH_jk/dq_i) dq_j dq_k along the joints (base velocity zero: then the
    configuration's derivative is the velocity), on random trees with prismatic joints."""
    rng = np.random.default_rng(8 + kind)
    model = random_tree(rng, kind, 8, prismatic=True)
    assert (model.joint_type == PRISMATIC).any()
    ref, data = model_ref(model), make_data(model)
    nb0 = model.n_base
    shift = 0 if kind == PLANAR else 1
    n, eps = model.v_index.shape[0], 1e-6
    q, v = _state(rng, model)
    v[:nb0] = 0.0
    dH = np.zeros((n, n, n))
    for k in range(nb0, n):
        e = np.zeros(q.shape[0])
        e[k + shift] = eps
        dH[:, :, k] = (mass_matrix(ref, data, q + e).copy() - mass_matrix(ref, data, q - e).copy()) / (2 * eps)
    expected = np.einsum("ijk,j,k->i", dH, v, v) - 0.5 * np.einsum("jki,j,k->i", dH, v, v)
    np.testing.assert_allclose(bias_forces(ref, data, q, v), expected, rtol=0, atol=1e-6 * np.abs(expected).max())


def test_tip_jacobian_with_prismatic_joints_and_tilted_axes_by_finite_differences():
    robot = load_robot(JOINT_ROBOTS / "spatial_joints.yaml")
    rng = np.random.default_rng(9)
    q, _ = _state(rng, robot.model)
    eps = 1e-6
    for arm in robot.arm_names:
        J = robot.tip_jacobian(q, arm)
        for c in range(robot.n_base, robot.nv):
            e = np.zeros(robot.nq)
            e[c + 1] = eps
            plus, minus = robot.forward_kinematics(q + e).tip(arm), robot.forward_kinematics(q - e).tip(arm)
            np.testing.assert_allclose((plus[1] - minus[1]) / (2 * eps), J[:3, c], atol=1e-8)
            dR = (plus[0] - minus[0]) / (2 * eps) @ plus[0].T  # [omega]x for a unit rate of joint c
            np.testing.assert_allclose([dR[2, 1], dR[0, 2], dR[1, 0]], J[3:, c], atol=1e-6)


def test_joint_field_of_a_link_is_validated_with_its_location(tmp_path):
    text = (JOINT_ROBOTS / "planar_prismatic.yaml").read_text()
    text = text.replace("axis: [1.0, 1.0, 0.0]", "axis: [1.0, 0.0, 1.0]")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SpacectlFileError) as err:
        load_robot(path)
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if "axis: [1.0, 0.0, 1.0]" in ln)
    assert str(err.value).startswith(f"{path}:{line}:")
    assert "arms.arm.links.1.joint.axis: a planar robot's prismatic joints slide in the x-y plane" in str(err.value)
    path.write_text(text.replace("type: prismatic", "type: helical"))
    with pytest.raises(SpacectlFileError, match=r"links\.1\.joint\.type"):
        load_robot(path)


def test_forward_dynamics_reports_a_mass_matrix_that_is_not_positive_definite():
    robot = load_robot(ROBOTS / "paper_dual_arm.yaml")
    q = np.zeros(robot.nq)
    bad = robot.with_links({("arm1", 3): {"mass": -200.0}})
    with pytest.raises(NotPositiveDefiniteError, match="not positive definite"):
        bad.forward_dynamics(q, np.zeros(robot.nv), np.zeros(robot.nv))
    assert np.isfinite(robot.forward_dynamics(q, np.zeros(robot.nv), np.ones(robot.nv))).all()


def test_the_loop_stops_a_run_whose_plant_has_no_cholesky_factor():
    import dataclasses

    from spacectl import load_scenario

    scenario = load_scenario(ROOT / "scenarios" / "paper" / "case_a.yaml")
    sim = scenario.spec.simulation.model_copy(update={"duration": 0.05})
    short = dataclasses.replace(scenario, spec=scenario.spec.model_copy(update={"simulation": sim}))
    bad = dataclasses.replace(short, plant=short.plant.with_links({("arm1", 3): {"mass": -200.0}}))
    run = spacectl.simulate(bad, "ctc")
    assert run.status == "diverged" and run.diverged_at == 0.0
    assert run.reason == "mass matrix not positive definite at t=0 s"
    assert spacectl.simulate(short, "ctc").reason is None
