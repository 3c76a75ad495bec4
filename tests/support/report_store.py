"""A small run store for the report tests: short copies of the paper cases shipped in a scenarios folder of
the test's own (so that their hashes are "the shipped ones" for a report pointed at that folder), a
reference-latency diagnostic of our own, a study that is not the paper's, and a changed scenario that keeps
the name ``case_c``."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import spacectl
from spacectl.scenario.load import load_scenario, resolved_document
from spacectl.store.provenance import provenance, utc_now
from spacectl.store.runs import write_run

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
ROBOT = REPO / "scenarios" / "robots" / "paper_dual_arm.yaml"
DURATION = 0.3  # s of simulated time: enough for every controller to move, short enough to be quick


@dataclass(frozen=True)
class ReportStore:
    scenarios: Path  # the folder the report takes for the shipped scenarios
    paper: Path  # the store of the (short) paper cases and the diagnostic
    study: Path  # a store with a non-paper scenario only
    impostor: Path  # a store with a scenario named case_c whose content differs


def store_runs(root: Path, scenario_file: Path, controllers: tuple[str, ...] | None = None) -> None:
    scenario = load_scenario(scenario_file)
    doc = resolved_document(scenario_file)
    for name in controllers or tuple(scenario.controllers):
        run = spacectl.simulate(scenario, name)
        prov = provenance(doc, wall_time=run.wall_time, started_at=utc_now())
        write_run(root, scenario.name, name, run, doc, prov)


def _short_paper(folder: Path) -> None:
    folder.mkdir(parents=True)
    for path in PAPER.glob("*.yaml"):
        text = path.read_text().replace("robot: ../robots/paper_dual_arm.yaml", f"robot: {ROBOT}")
        if path.name == "case_a.yaml":
            text = text.replace("duration: 10.0", f"duration: {DURATION}")
        (folder / path.name).write_text(text)


def make_report_store(base: Path) -> ReportStore:
    scenarios = base / "scenarios"
    _short_paper(scenarios / "paper")
    diagnostics = scenarios / "diagnostics"
    diagnostics.mkdir()
    (diagnostics / "latency_case_a.yaml").write_text(
        "name: latency_case_a\ndescription: a stand-in for the reference-latency diagnostic of Case A\n"
        "extends: ../paper/case_a.yaml\ncontrollers: {ctc: null}\n"
    )
    paper = base / "paper_runs"
    for name in ("case_a", "case_a_ctc_1ms", "case_b", "case_c", "case_d"):
        store_runs(paper, scenarios / "paper" / f"{name}.yaml")
    store_runs(paper, diagnostics / "latency_case_a.yaml")

    own = base / "own"
    own.mkdir()
    (own / "study.yaml").write_text(
        "name: my_study\ndescription: 'A heavier payload <script>alert(1)</script> & a fourth controller'\n"
        f"extends: {scenarios / 'paper' / 'case_c.yaml'}\n"
        "plant: {links: {arm1.3: {mass: 16.0}}}\n"
        "controllers:\n  tde_smc_fast: {type: tde_smc, period: 0.0005, h_bar: [10, 10, 20, 1, 1, 1, 1, 1, 1],"
        " lambda: 5.0, gain: [0.5, 0.5, 0.5, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3], boundary_layer: 0.05}\n"
    )
    (own / "case_c.yaml").write_text(
        f"extends: {scenarios / 'paper' / 'case_c.yaml'}\nplant: {{links: {{arm2.3: {{mass: 20.0}}}}}}\n"
    )
    study = base / "study_runs"
    store_runs(study, own / "study.yaml", ("ctc", "tde_smc", "tde_smc_fast"))
    impostor = base / "impostor_runs"
    store_runs(impostor, own / "case_c.yaml", ("tde_smc", "ctc_smc"))
    return ReportStore(scenarios, paper, study, impostor)


def copy_store(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst
