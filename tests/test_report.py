"""The Markdown report: ours beside the paper's Table 4, diverged runs listed, claims evaluated."""

from __future__ import annotations

from pathlib import Path

from spacectl.metrics import metrics
from spacectl.provenance import provenance, utc_now
from spacectl.report import render_markdown
from spacectl.scenario_loader import load_scenario, resolved_document
from spacectl.store import write_run

PAPER = Path(__file__).parents[1] / "scenarios" / "paper"


def _store(root: Path, scenario_file: Path) -> dict:
    scenario = load_scenario(scenario_file)
    doc = resolved_document(scenario_file)
    out = {}
    for name in scenario.controllers:
        run = scenario.simulate(name)
        write_run(root, scenario.name, name, run, doc, provenance(doc, wall_time=run.wall_time, started_at=utc_now()))
        out[name] = metrics(run)
    return out


def test_report_puts_paper_values_beside_ours(tmp_path):
    ours = _store(tmp_path, PAPER / "case_a.yaml")
    _store(tmp_path, PAPER / "case_a_ctc_1ms.yaml")
    text = render_markdown(tmp_path)
    assert "| A | TDE-SMC | paper | 8.42e-06 | 2.13e-06 | 1.50e-04 |" in text
    ours_tde = " | ".join(f"{v:.2e}" for v in ours["tde_smc"].rms_error.values())
    assert f"| A | TDE-SMC | spacectl | {ours_tde} |" in text
    assert "| case_a_ctc_1ms | ctc | 0.033 |" in text
    assert "1. *Case A: both SMCs 1-2 orders of magnitude more accurate than CTC.*" in text
    assert "**does not hold**" in text  # the exact-model CTC beats both SMCs
