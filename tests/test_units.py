"""Units written once on the file fields (spacectl.schema.units), read back by field_unit and the JSON Schema,
and true to the laws: CTC's force-level K_P, K_D (Eq. 25) are a force per error, per DOF."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support.cli import Cli
from support.robots import PAPER_Q0

from spacectl.control.ctc import TYPE as CTC
from spacectl.control.ctc import CTCConfig
from spacectl.control.ctc_smc import SlidingConfig
from spacectl.control.tde_smc import TDESMCConfig
from spacectl.model.coordinates import dof_units
from spacectl.schema.robot import InertiaSpec, LinkSpec
from spacectl.schema.scenario import NoiseSpec, SimulationSpec, SineSpec, StepSpec, TrajectorySpec
from spacectl.schema.units import field_unit

DOFS = ["base_x", "base_yaw", "arm1_j1"]  # a length, the base's attitude, a joint


def test_ctc_gains_are_a_force_per_error(paper_robot) -> None:
    """F = H q''_d + C + K_P e + K_D e' (ctc.py): K_P e is added to a force as it is, so K_P is in force per
    position unit of its DOF, K_D in force per velocity unit; field_unit says the same for each DOF."""
    kp, kd = np.linspace(1.0, 9.0, 9), np.linspace(0.5, 4.5, 9)
    ctc = CTC.build("ctc", CTCConfig(period=1e-3, kp=kp.tolist(), kd=kd.tolist()), paper_robot)
    rng = np.random.default_rng(7)
    dq, ddq_d, e, de = (rng.normal(size=9) for _ in range(4))
    model, data = paper_robot.kernel_model, paper_robot.data
    none = np.zeros((0, 9))  # no signals asked for
    F = ctc.law(ctc.params, ctc.new_memory(), model, data, 0.0, 1e-3, PAPER_Q0, dq, PAPER_Q0, dq, ddq_d, e, de, none)
    feedforward = paper_robot.mass_matrix(PAPER_Q0) @ ddq_d + paper_robot.bias_forces(PAPER_Q0, dq)
    np.testing.assert_allclose(F - feedforward, kp * e + kd * de, rtol=1e-9, atol=1e-9)
    for dof in paper_robot.dof_names:
        position, _, force = dof_units(dof)
        assert field_unit(CTCConfig, "kp", dof) == f"{force}/{position}"
        assert field_unit(CTCConfig, "kd", dof) == f"{force} s/{position}"


@pytest.mark.parametrize(
    ("model", "name", "expected"),
    [
        (SimulationSpec, "duration", ["s"] * 3),
        (SimulationSpec, "max_error", ["m", "rad", "rad"]),
        (TrajectorySpec, "reference_latency", ["s"] * 3),
        (SineSpec, "amplitude", ["N", "N m", "N m"]),
        (SineSpec, "omega", ["rad/s"] * 3),
        (StepSpec, "amplitude", ["N", "N m", "N m"]),
        (NoiseSpec, "std", ["N", "N m", "N m"]),
        (SlidingConfig, "lambda", ["1/s"] * 3),  # the YAML name
        (SlidingConfig, "lambda_", ["1/s"] * 3),  # the Python one
        (SlidingConfig, "boundary_layer", ["m/s", "rad/s", "rad/s"]),  # psi bounds s = e' + Lambda e
        (TDESMCConfig, "h_bar", ["kg", "kg m^2", "kg m^2"]),
        (LinkSpec, "mass", ["kg"] * 3),
        (InertiaSpec, "zz", ["kg m^2"] * 3),
    ],
)
def test_field_unit_per_dof(model, name: str, expected: list[str]) -> None:
    assert [field_unit(model, name, dof) for dof in DOFS] == expected


def test_field_unit_without_a_dof_names_both_and_none_for_a_count() -> None:
    assert field_unit(CTCConfig, "kp") == "N/m | N m/rad"
    assert field_unit(SimulationSpec, "duration") == "s"
    assert field_unit(NoiseSpec, "seed") is None and field_unit(SimulationSpec, "substeps") is None
    with pytest.raises(KeyError, match="no field 'kq'"):
        field_unit(CTCConfig, "kq")


def test_the_json_schema_carries_the_units(cli: Cli) -> None:
    """spacectl schema scenario: the same units, for editors and other tools."""
    schema = json.loads(cli("schema", "scenario").stdout)
    defs = schema["$defs"]
    assert defs["SimulationSpec"]["properties"]["duration"]["unit"] == "s"
    assert defs["controller_ctc"]["properties"]["kp"]["unit"] == {"linear": "N/m", "rotational": "N m/rad"}
