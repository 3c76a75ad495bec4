"""The report's settings listing, the differences between scenarios, the layout of wide tables and the limit
on the runs of one report: the parts that need no simulated run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from support.cli import Cli
from support.fake_runs import DOC, fake_run, prov

from spacectl.files.shipped import scenarios_root
from spacectl.scenario.load import resolved_document
from spacectl.store.runs import write_run
from spacectl.views.compare_text import table_width
from spacectl.views.report.collect import TooManyRunsError, collect
from spacectl.views.report.settings import ABSENT, differences, plant_against_model, scenario_settings
from spacectl.views.report.tables import PAGE_COLUMNS, Cell, Row, Table

SHIPPED = scenarios_root()


def _rows(document: dict) -> dict[str, tuple[str, str, bool]]:
    return {s.path: (s.value, s.meaning, s.default) for sec in scenario_settings(document) for s in sec.settings}


def test_case_c_settings_name_its_payload_goals_and_units() -> None:
    """Case C's 3 kg payload (plant only), its grasp targets, the integrator, the periods and the gains, each
    with the unit its schema gives."""
    doc = resolved_document(SHIPPED / "paper" / "case_c.yaml")
    rows = _rows(doc)
    assert rows["payload.arm1.plant.mass"][:2] == ("3", "kg")
    assert rows["payload.arm2.plant.com"] == ("[-0.3, 0, 0]", "CoM in the end-effector frame (m)", False)
    assert "kg m^2" in rows["payload.arm1.plant.inertia.zz"][1]
    assert not any(path.startswith("payload.arm1.model") for path in rows)  # the model has none
    assert rows["trajectory.goals.arm1.tip"][0] == "[3.2, 1.4]" and "(m)" in rows["trajectory.goals.arm1.tip"][1]
    assert rows["trajectory.goals.arm2.attitude_deg"][0] == "30"
    assert rows["simulation.integrator"][0] == "rk4" and rows["simulation.max_step"][1] == "longest RK4 step (s)"
    assert rows["controllers.ctc.period"] == ("0.00025", "sampling period delta (s)", False)
    assert "N/m" in rows["controllers.ctc.kp"][1] and "N m s/rad" in rows["controllers.ctc.kd"][1]
    assert "(1/s)" in rows["controllers.tde_smc.lambda"][1] and "(N, N m)" in rows["controllers.tde_smc.gain"][1]
    assert rows["controllers.tde_smc.type"][1].startswith("TDE-based sliding-mode control")
    assert "N on base_x, base_y; N m on base_yaw" in rows["disturbances.0.dofs"][1]
    assert rows["disturbances.0.sines.1.amplitude"][0] == "0.2"
    assert rows["trajectory.reference_latency"] == ("0", rows["trajectory.reference_latency"][1], True)  # default
    said = plant_against_model(doc)
    assert len(said) == 2 and all("in the plant 3 kg" in s and "in the controllers' model none" in s for s in said)
    assert "folded into link arm1.3" in said[0] and "folded into link arm2.3" in said[1]


def test_a_mismatched_payload_and_a_link_override_are_both_said() -> None:
    doc = resolved_document(SHIPPED / "paper" / "case_a.yaml")
    assert plant_against_model(doc) == []
    doc["payload"] = {"arm2": {"plant": {"mass": 5.0}, "model": {"mass": 2.0, "com": [0.1, 0.0, 0.0]}}}
    doc["plant"] = {"links": {"arm1.2": {"mass": 16.5}}}
    said = plant_against_model(doc)
    assert said[0] == "link arm1.2: in the plant {mass: 16.5}; in the controllers' model the robot file's."
    assert "in the plant 5 kg, CoM [0, 0, 0] m, a point mass" in said[1]
    assert "in the controllers' model 2 kg, CoM [0.1, 0, 0] m" in said[1]
    rows = _rows(doc)
    assert rows["payload.arm2.model.mass"][:2] == ("2", "kg") and rows["plant.links.arm1.2.mass"][:2] == ("16.5", "kg")


def test_a_section_the_schema_does_not_know_is_listed_as_it_comes() -> None:
    """A new section (telemetry, say) shows up without a change to the listing or the templates."""
    doc = resolved_document(SHIPPED / "paper" / "case_a.yaml")
    doc["telemetry"] = {"imu": {"noise": [0.1, 0.2], "rate": 100}, "joints": [{"bias": 0.01}]}
    sections = {s.key: s for s in scenario_settings(doc)}
    assert [(r.path, r.value) for r in sections["telemetry"].settings] == [
        ("telemetry.imu.noise", "[0.1, 0.2]"),
        ("telemetry.imu.rate", "100"),
        ("telemetry.joints.0.bias", "0.01"),
    ]
    assert list(sections)[-1] == "telemetry" and "robot" not in sections and "name" not in sections


def test_differences_are_the_fields_that_differ_only() -> None:
    docs = {name: resolved_document(SHIPPED / "paper" / f"{name}.yaml") for name in ("case_b", "case_c")}
    rows = dict(differences(docs))
    assert rows["payload.arm1.plant.mass"] == [ABSENT, "3"]
    assert all(path.startswith("payload.") for path in rows), rows  # Case C is Case B plus the payload
    docs["case_b"] = {**docs["case_b"], "controllers": {**docs["case_b"]["controllers"]}}
    docs["case_b"]["controllers"]["ctc"] = {**docs["case_b"]["controllers"]["ctc"], "period": 0.001}
    assert dict(differences(docs))["controllers.ctc.period"] == ["0.001", "0.00025"]
    assert differences({"a": docs["case_c"], "b": {**docs["case_c"], "name": "other"}}) == []


def _wide(dofs: int, runs: int = 3) -> Table:
    headers = [f"j{k}_joint [rad]" for k in range(dofs)]
    rows = [
        Row(
            [f"scenario_{i // 2}", f"ctl_{i}"],
            [Cell(f"{(i + 1) * (k + 1):.3g}e-05", best=i == k % runs) for k in range(dofs)],
        )
        for i in range(runs)
    ]
    rows.append(Row(["scenario_9", "diverging"], note="diverged at t = 1.25 s"))
    return Table("t", "", ["scenario", "controller"], headers, rows, "t", turned_label="DOF [unit]")


def test_a_wide_table_turns_and_splits_keeping_every_mark() -> None:
    """compare's rule: one row per run while it fits, else one row per DOF and a column per run, split."""
    narrow = _wide(6)
    assert narrow.parts() == [narrow]
    wide = _wide(23)
    parts = wide.parts()
    assert len(parts) == 1 and parts[0].label_headers == ["DOF [unit]"]
    turned = parts[0]
    assert [r.labels[0] for r in turned.rows] == ["status", *wide.headers]
    assert turned.headers == [f"scenario_{i // 2}\nctl_{i}" for i in range(3)] + ["scenario_9\ndiverging"]
    assert [c.text for c in turned.rows[0].cells] == ["ok", "ok", "ok", "diverged at t = 1.25 s"]
    marks = {(r.labels[0], turned.headers[j]) for r in turned.rows for j, c in enumerate(r.cells) if c.best}
    expected = {(h, turned.headers[k % 3]) for k, h in enumerate(wide.headers)}
    assert marks == expected and len(marks) == 23
    many = _wide(15, runs=20).parts(80)
    assert len(many) > 1 and [t.title for t in many][-1] == f"t ({len(many)}/{len(many)})"
    assert sum(len(t.headers) for t in many) == 21
    for part in many:
        cells = [[r.labels[0].replace(" ", "\n"), *(c.text for c in r.cells)] for r in part.rows]
        headers = [part.label_headers[0].replace(" ", "\n"), *(h.replace(" ", "\n") for h in part.headers)]
        assert table_width(headers, cells) <= 80


def test_a_wrapping_table_splits_by_columns_never_turns() -> None:
    rows = [Row([f"field.{k}"], [Cell(f"value {k} " * 3) for _ in range(30)]) for k in range(4)]
    table = Table("diff", "", ["field"], [f"scenario_{j}" for j in range(30)], rows, "d", wrap=True)
    parts = table.parts()
    assert len(parts) > 1 and all(p.label_headers == ["field"] and p.wrap for p in parts)
    assert [h for p in parts for h in p.headers] == table.headers
    assert all([r.labels for r in p.rows] == [r.labels for r in rows] for p in parts)
    assert PAGE_COLUMNS >= 100


def _fake_store(root: Path, runs: int) -> Path:
    for i in range(runs):
        run = fake_run()
        write_run(root, f"s{i}", "ctl", run, {**DOC, "name": f"s{i}"}, prov())
    return root


def test_a_report_of_more_runs_than_its_limit_is_refused_before_reading_them(tmp_path: Path) -> None:
    store = _fake_store(tmp_path / "runs", 3)
    with pytest.raises(TooManyRunsError, match=r"3 runs, more than a report draws \(--max-runs 2"):
        collect([store], max_runs=2)
    assert len(collect([store], max_runs=3).groups) == 3
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "sweep.json").write_text(json.dumps({}))
    inside = _fake_store(sweep / "s0", 2)
    with pytest.raises(TooManyRunsError, match=f"spacectl report {sweep} -o FILE"):
        collect([inside], max_runs=1)


@pytest.mark.slow
def test_cli_refuses_a_report_over_the_limit_and_writes_nothing(cli: Cli, tmp_path: Path) -> None:
    store = _fake_store(tmp_path / "runs", 3)
    out = tmp_path / "r.html"
    refused = cli.process("report", store, "-o", out, "--max-runs", "2")
    assert refused.exit_code == 2 and "Traceback" not in refused.output
    lines = refused.stderr.strip().splitlines()
    assert len(lines) == 1 and "3 runs" in lines[0] and "--max-runs" in lines[0], lines
    assert "spacectl report SWEEP_DIR -o FILE" in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == [store]
    done = cli.process("report", store, "-o", out, "--max-runs", "3")
    assert done.exit_code == 0 and out.is_file()


def test_a_disturbance_on_a_prismatic_dof_is_in_newtons() -> None:
    """The note on a disturbance's DOFs takes each DOF's force unit from the robot's joint types."""
    from spacectl.views.report.settings import scenario_settings

    path = Path(__file__).parent / "data" / "branched_hold.yaml"
    document = resolved_document(path)
    document["disturbances"] = [{"dofs": ["finger_right", "finger_left"], "terms": [{"constant": 0.1}]}]
    rows = [s for section in scenario_settings(document) for s in section.settings]
    note = next(s.meaning for s in rows if s.path == "disturbances.0.dofs")
    assert "N on finger_right; N m on finger_left" in note, note
