"""`spacectl bench-law` and :mod:`spacectl.run.lawcost`: the command runs, its JSON has the fields, its numbers
are positive and finite, bad input exits 2 with one line. No timed assertion: the figures are measurements."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from support.cli import Cli

from spacectl.run.lawcost import FORMAT, bench_law, cost_document, cost_markdown
from spacectl.run.simulation import simulate
from spacectl.scenario.load import load_scenario
from spacectl.sim.lawcost import law_states
from spacectl.sim.loop import sample_count

REPO = Path(__file__).resolve().parents[1]
CASE_C = REPO / "scenarios" / "paper" / "case_c.yaml"
SHORT = ("--set", "simulation.duration=0.05", "--calls", "50", "--repeats", "2")


def _positive(x: float) -> bool:
    return math.isfinite(x) and x > 0.0


def test_the_states_are_what_the_loop_gave_the_law() -> None:
    """Replayed states: the recorded q, dq, and e, de against the reference the controller received."""
    scenario = load_scenario(CASE_C, {"simulation.duration": 0.02, "trajectory.reference_latency": 0.003})
    run = simulate(scenario, "tde_smc")
    states = law_states(run, scenario.robot.model.kind, scenario.reference, 0.003)
    assert states.samples == run.t.size
    np.testing.assert_array_equal(states.q, run.q)
    np.testing.assert_array_equal(states.de, states.dr_d - run.dq)
    late = [scenario.reference.sample(scenario.robot.model.kind, t - 0.003)[0] for t in run.t]
    np.testing.assert_array_equal(states.r_d, np.array(late))
    assert not np.array_equal(states.r_d[-1], run.q_d[-1])  # the latency is seen: not the recorded q_d


def test_bench_law_figures_are_positive_and_finite() -> None:
    scenario = load_scenario(CASE_C, {"simulation.duration": 0.05})
    costs = bench_law(scenario, ["tde_smc", "ctc"], calls=100, repeats=3)
    assert [c.controller for c in costs] == ["tde_smc", "ctc"]
    for c in costs:
        assert c.compiled and c.samples == sample_count(0.05, c.period) and c.status == "ok"
        assert c.law.repeats == 3 and c.law.calls == 100
        assert c.law.low <= c.law.median <= c.law.high
        for x in (c.law.median, c.plant.median, c.loop_ns, c.calls_per_second, c.law_share):
            assert _positive(x), c
    doc = cost_document(scenario, costs)
    assert doc["format"] == FORMAT and doc["scenario"] == "case_c" and len(doc["scenario_sha256"]) == 64
    assert cost_markdown(doc).count("\n| ") == 2  # a row per controller below the header and its rule
    with pytest.raises(KeyError, match="no controller 'pd'"):
        bench_law(scenario, ["pd"])


@pytest.mark.slow
def test_bench_law_json_fields(cli: Cli, tmp_path: Path) -> None:
    """Through a real process: the JSON on stdout, the same document in -o FILE, the accuracy from a store."""
    store = tmp_path / "runs"
    ran = cli.process("run", "paper:case_c", "-c", "tde_smc", "--set", "simulation.duration=0.05", "--out", store)
    assert ran.exit_code == 0, ran.output
    out = tmp_path / "cost.json"
    ran = cli.process("bench-law", "paper:case_c", *SHORT, "--runs", store, "--format", "json", "-o", out)
    assert ran.exit_code == 0, ran.output
    doc = json.loads(ran.stdout)
    assert json.loads(out.read_text()) == doc
    assert [c["controller"] for c in doc["controllers"]] == ["ctc", "ctc_smc", "tde_smc"]
    for c in doc["controllers"]:
        for key in ("median_ns", "min_ns", "max_ns"):
            assert _positive(c["law"][key]) and _positive(c["plant_per_sample"][key])
        assert _positive(c["calls_per_s"]) and _positive(c["loop_ns_per_sample"]) and _positive(c["law_share"])
    accuracy = {c["controller"]: c["accuracy"] for c in doc["controllers"]}
    assert accuracy["ctc"] is None and accuracy["tde_smc"]["same_scenario"] is True
    stored = json.loads((store / "case_c" / "tde_smc" / "metrics.json").read_text())
    assert accuracy["tde_smc"]["max_rms_error"] == max(stored["rms_error"].values())
    report = tmp_path / "report.md"
    ran = cli.process("report", store, "-o", report, "--law-cost", out)
    assert ran.exit_code == 0, ran.output
    page = report.read_text()
    assert "### Cost of each law: case_c" in page
    row = next(line for line in page.splitlines() if line.startswith("| tde_smc | tde_smc | 1 ms |"))
    assert (
        f"{doc['controllers'][2]['law']['median_ns']:.0f}" in row and f"{max(stored['rms_error'].values()):.3e}" in row
    )
    text = cli.process("bench-law", "paper:case_c", *SHORT, "-c", "tde_smc", env={"COLUMNS": "200"})
    assert text.exit_code == 0 and "tde_smc" in text.stdout and "ctc_smc" not in text.stdout, text.output


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "says"),
    [
        (("-c", "pd"), "--controller pd: scenario 'case_c' has none"),
        (("--runs", "no/such/store"), "--runs no/such/store: no such run store"),
        (("--calls", "0"), "--calls"),
        (("--set", "simulation.duration=-1"), "simulation.duration"),
    ],
)
def test_bad_input_exits_2_with_one_line(cli: Cli, tmp_path: Path, args: tuple[str, ...], says: str) -> None:
    ran = cli.process("bench-law", "paper:case_c", *args, "-o", tmp_path / "cost.json", cwd=tmp_path)
    assert ran.exit_code == 2, ran.output
    assert says in ran.stderr and "Traceback" not in ran.stderr
    assert not (tmp_path / "cost.json").exists()


@pytest.mark.slow
def test_report_refuses_a_file_that_is_no_bench_law_json(cli: Cli, tmp_path: Path) -> None:
    store = tmp_path / "runs"
    assert cli("run", "paper:case_c", "-c", "tde_smc", "--set", "simulation.duration=0.01", "-o", store).exit_code == 0
    other = tmp_path / "metrics.json"
    other.write_text((store / "case_c" / "tde_smc" / "metrics.json").read_text())
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "spacectl-bench-law",\n "controllers": [}')
    for path, says in ((other, "not a bench-law JSON file"), (broken, f"{broken}:2:")):
        ran = cli.process("report", store, "-o", tmp_path / "r.md", "--law-cost", path)
        assert ran.exit_code == 2 and says in ran.stderr and len(ran.stderr.splitlines()) == 1, ran.output
        assert not (tmp_path / "r.md").exists()


def _doc(**law_ns: float) -> dict:
    rows = [
        {"controller": name, "type": name, "law": {"median_ns": ns}, "law_share": 0.1} for name, ns in law_ns.items()
    ]
    return {"controllers": rows}


def test_the_efficiency_claim_is_judged_on_the_file() -> None:
    from spacectl.views.report.lawcost import efficiency

    assert "): holds." in efficiency(_doc(tde_smc=900.0, ctc=2000.0, ctc_smc=2500.0))
    assert "does not hold" in efficiency(_doc(tde_smc=2100.0, ctc=2000.0, ctc_smc=2500.0))
    assert efficiency(_doc(ctc=2000.0, ctc_smc=2500.0)) is None


def _plain_pd(params, memory, model, data, t, delta, q, dq, q_d, dq_d, ddq_d, e, de):
    return 100.0 * e + 10.0 * de


def test_a_plain_python_law_is_measured_uncompiled() -> None:
    """A law numba does not compile runs in the drivers' source, as in the loop's, and says so."""
    import dataclasses

    scenario = load_scenario(CASE_C, {"simulation.duration": 0.01})
    tde_smc = scenario.controllers["tde_smc"]
    scenario.controllers["tde_smc"] = dataclasses.replace(tde_smc, law=_plain_pd, signals=())  # a law of no signals
    (cost,) = bench_law(scenario, ["tde_smc"], calls=20, repeats=2)
    assert not cost.compiled and cost.samples == sample_count(0.01, cost.period)
    assert _positive(cost.law.median) and _positive(cost.plant.median)
