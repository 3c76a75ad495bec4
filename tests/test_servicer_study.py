"""The study on a robot nobody here wrote (issue 18): scenarios/studies/servicer_capture.yaml, a UR5 and a
Franka Panda read from their vendored URDF files onto a servicer base, under the three controllers with
gains relative to the inertia. Each controller tracks, and a run re-runs from its folder alone (the robot
inlined, no URDF read) to the same numbers."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from support.cli import Cli

from spacectl.files.yamlio import load_yaml

REPO = Path(__file__).resolve().parents[1]
STUDY = REPO / "scenarios" / "studies" / "servicer_capture.yaml"
CONTROLLERS = ("ctc", "ctc_smc", "tde_smc")


@pytest.mark.slow
def test_the_three_controllers_track_on_the_imported_robot_and_rerun_from_the_folder(cli: Cli, tmp_path: Path):
    copy = tmp_path / "scenarios"
    shutil.copytree(REPO / "scenarios", copy)  # the URDFs removed below, so the re-run cannot read them
    ran = cli.process("run", copy / "studies" / STUDY.name, "--out", tmp_path / "runs", "--quiet")
    assert ran.exit_code == 0, ran.output
    for name in CONTROLLERS:
        metrics = json.loads((tmp_path / "runs" / "servicer_capture" / name / "metrics.json").read_text())
        assert metrics["status"] == "ok"
        rms = metrics["rms_error"]
        assert set(rms) >= {"ur5_shoulder_pan_joint", "panda_joint7"}, "the DOFs are the files' joint names"
        # tracking: every joint within 0.05 rad (3 deg) RMS, the base within 1 mm and 1 mrad, under disturbances
        # and a 2 kg object in each hand that the controllers' model does not have
        assert max(v for k, v in rms.items() if not k.startswith("base_")) < 0.05, (name, rms)
        assert max(v for k, v in rms.items() if k.startswith("base_")) < 1e-3, (name, rms)

    shutil.rmtree(copy / "robots" / "vendor")
    folder = tmp_path / "runs" / "servicer_capture" / "tde_smc"
    stored = load_yaml(folder / "scenario.yaml").data
    assert "file" not in json.dumps(stored["robot"]["arms"]), "the stored scenario inlines the expanded arms"
    again = cli.process("run", folder / "scenario.yaml", "--out", tmp_path / "again", "--quiet")
    assert again.exit_code == 0, again.output
    first = json.loads((folder / "metrics.json").read_text())
    second = json.loads((tmp_path / "again" / "servicer_capture" / "tde_smc" / "metrics.json").read_text())
    assert second["rms_error"] == first["rms_error"]
    assert second["rms_input"] == first["rms_input"]
