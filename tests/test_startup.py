"""What spacectl run does once instead of per run, or ahead of time, still gives what it gave (bench_startup.py
measures the time)."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_store import DOC, fake_run, prov

from spacectl.record import record_run
from spacectl.scenario_loader import dump_yaml, load_scenario
from spacectl.store import SCENARIO_FILE, write_run
from spacectl.yamlio import load_yaml, parse_yaml

ROOT = Path(__file__).resolve().parents[1]
CASE_C = ROOT / "scenarios" / "paper" / "case_c.yaml"


@pytest.fixture(scope="module")
def case_c():
    return load_scenario(CASE_C)


def test_document_yaml_is_dumped_once_and_is_the_document(case_c) -> None:
    assert case_c.document_yaml is case_c.document_yaml  # one dump for every run of the scenario
    assert case_c.document_yaml == dump_yaml(case_c.document)
    assert parse_yaml(case_c.document_yaml).data == case_c.document


def test_write_run_stores_the_given_dump_or_dumps_the_document(tmp_path: Path) -> None:
    given = write_run(tmp_path, "synthetic", "given", fake_run(), DOC, prov(), document_yaml=dump_yaml(DOC))
    dumped = write_run(tmp_path, "synthetic", "dumped", fake_run(), DOC, prov())
    assert (given / SCENARIO_FILE).read_text() == (dumped / SCENARIO_FILE).read_text()
    assert load_yaml(given / SCENARIO_FILE).data == DOC


def test_every_run_of_a_scenario_stores_its_resolved_document(case_c, tmp_path: Path, monkeypatch) -> None:
    run = fake_run(dofs=case_c.robot.dof_names, nq=case_c.robot.nq)
    monkeypatch.setattr(type(case_c), "simulate", lambda self, controller, **kwargs: run)
    for controller in ("ctc", "tde_smc"):
        path = record_run(case_c, controller, tmp_path, case_c.name, command=["spacectl", "run"]).path
        assert load_yaml(path / SCENARIO_FILE).data == case_c.document
