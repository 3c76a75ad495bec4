"""spacectl.views.check: tolerances, the comparison of runs with a baseline, the drift rows and renderers."""

from __future__ import annotations

import copy
import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest

from spacectl.store.runs import StoredRun
from spacectl.views.check import (
    Baseline,
    Tolerances,
    check,
    drift_cells,
    make_baseline,
    render_json,
    render_junit,
    render_markdown,
)

DOFS = ("base_x", "arm1_j1")


def _metrics(scenario: str, controller: str, scale: float = 1.0, status: str = "ok") -> dict[str, Any]:
    ok = status == "ok"

    def per_dof(base: float) -> dict[str, float] | None:
        return {d: base * scale * (i + 1) for i, d in enumerate(DOFS)} if ok else None

    return {
        "scenario": scenario,
        "controller": controller,
        "status": status,
        "diverged_at": None if ok else 0.033,
        "rms_error": per_dof(1e-5),
        "rms_input": per_dof(2.0),
        "peak_error": per_dof(3e-5),
        "final_error": per_dof(1e-7),
        "momentum_drift": {"linear": 1e-13, "angular": 2e-13} if ok else None,
        "samples": 101 if ok else 34,
    }


def _run(scenario: str, controller: str, sha: str = "s1", **kw: Any) -> StoredRun:
    prov = {"spacectl_version": "0.1.0", "git_commit": "c0ffee", "scenario_sha256": sha, "robot_sha256": "r"}
    return StoredRun(Path(scenario, controller), _metrics(scenario, controller, **kw), prov)


RUNS = [_run("a", "ctc"), _run("a", "smc"), _run("b", "ctc", status="diverged")]


def _baseline(tolerances: Tolerances | None = None, runs: list[StoredRun] = RUNS) -> Baseline:
    return Baseline.model_validate(make_baseline(runs, tolerances or Tolerances(), "test"))


def _moved(run: StoredRun, metric: str, dof: str, factor: float) -> StoredRun:
    m = copy.deepcopy(run.metrics)
    m[metric][dof] *= factor
    return StoredRun(run.path, m, run.provenance)


def test_unchanged_runs_pass_and_the_baseline_round_trips() -> None:
    document = make_baseline(RUNS, Tolerances(), "why")
    assert json.loads(json.dumps(document)) == document
    result = check(_baseline(), RUNS)
    assert result.passed
    assert result.summary().startswith("ok: 3 runs, ")


def test_beyond_tolerance_fails_within_passes() -> None:
    t = Tolerances(rtol=1e-6, atol=0.0)
    assert check(_baseline(t), [_moved(RUNS[0], "rms_error", "arm1_j1", 1 + 0.9e-6), *RUNS[1:]]).passed
    result = check(_baseline(t), [_moved(RUNS[0], "rms_error", "arm1_j1", 1 + 1.1e-6), *RUNS[1:]])
    assert not result.passed
    [drift] = result.drifts
    assert drift_cells(drift) == [
        "a/ctc",
        "rms_error",
        "arm1_j1",
        "2.000000e-05",
        "2.000002e-05",
        "+1.10e-06",
        "rtol 1e-06, atol 0",
    ]
    assert [r.passed for r in result.runs] == [False, True, True]


def test_the_absolute_floor_covers_round_off_level_values() -> None:
    moved = _moved(RUNS[0], "momentum_drift", "angular", 10.0)  # 2e-13 -> 2e-12: round-off moving about
    assert check(_baseline(), [moved, *RUNS[1:]]).passed  # default momentum_drift atol 1e-10
    assert check(_baseline(), [moved, *RUNS[1:]], atol=0.0, rtol=0.0).passed  # rtol/atol: the defaults only
    strict = Tolerances(metrics={})
    assert not check(_baseline(strict), [moved, *RUNS[1:]]).passed  # atol 1e-12 alone does not


@pytest.mark.parametrize(
    ("tolerances", "metric", "dof", "run", "passes"),
    [
        ({"metrics": {"rms_input": {"rtol": 1e-3}}}, "rms_input", "base_x", 0, True),
        ({"metrics": {"rms_input": {"rtol": 1e-3}}}, "rms_error", "base_x", 0, False),
        ({"dofs": {"base_x": {"rtol": 1e-3}}}, "peak_error", "base_x", 0, True),
        ({"dofs": {"base_x": {"rtol": 1e-3}}}, "peak_error", "arm1_j1", 0, False),
        ({"runs": {"a/smc": {"rtol": 1e-3}}}, "final_error", "arm1_j1", 1, True),
        ({"runs": {"a/smc": {"rtol": 1e-3}}}, "final_error", "arm1_j1", 0, False),
        ({"runs": {"a/ctc": {"metrics": {"rms_error": {"rtol": 1e-3}}}}}, "rms_error", "base_x", 0, True),
        ({"runs": {"a/ctc": {"dofs": {"base_x": {"rtol": 1e-3}}}}}, "rms_input", "base_x", 0, True),
        ({"runs": {"a/ctc": {"dofs": {"base_x": {"rtol": 1e-3}}}}}, "rms_input", "base_x", 1, False),
        # the more specific setting wins: the run's own rtol over the metric's
        (
            {"metrics": {"rms_error": {"rtol": 1e-3}}, "runs": {"a/ctc": {"rtol": 1e-9}}},
            "rms_error",
            "base_x",
            0,
            False,
        ),
    ],
)
def test_per_metric_dof_and_run_tolerances(tolerances: dict, metric: str, dof: str, run: int, passes: bool) -> None:
    base = _baseline(Tolerances.model_validate(tolerances))
    runs = list(RUNS)
    runs[run] = _moved(runs[run], metric, dof, 1 + 1e-4)
    result = check(base, runs)
    assert result.passed is passes
    if not passes:
        assert [(d.run, d.metric, d.dof) for d in result.drifts] == [(runs[run].path.as_posix(), metric, dof)]


def test_status_changes_fail_both_ways() -> None:
    diverged = _run("a", "ctc", status="diverged")
    result = check(_baseline(), [diverged, *RUNS[1:]])
    assert [(d.run, d.metric, d.baseline, d.now) for d in result.drifts] == [
        ("a/ctc", "status", "ok", "diverged at t=0.033 s")
    ]
    recovered = _run("b", "ctc")
    result = check(_baseline(), [*RUNS[:2], recovered])
    assert [(d.run, d.metric, d.baseline, d.now) for d in result.drifts] == [
        ("b/ctc", "status", "diverged at t=0.033 s", "ok")
    ]


def test_divergence_time_within_time_atol() -> None:
    def at(t: float) -> StoredRun:
        run = _run("b", "ctc", status="diverged")
        return StoredRun(run.path, {**run.metrics, "diverged_at": t}, run.provenance)

    assert check(_baseline(), [*RUNS[:2], at(0.04)]).passed  # 7 ms < 10 ms
    [drift] = check(_baseline(), [*RUNS[:2], at(0.05)]).drifts
    assert (drift.metric, drift.baseline, drift.now, drift.tolerance) == ("diverged_at", 0.033, 0.05, "atol 0.01 s")


def test_missing_and_extra_runs_fail() -> None:
    result = check(_baseline(), [RUNS[0], RUNS[2], _run("c", "ctc")])
    assert [(d.run, d.metric, d.now) for d in result.drifts] == [("a/smc", "run", "missing"), ("c/ctc", "run", "extra")]
    assert result.summary() == "FAIL: 2 of 4 runs differ from baseline, 2 missing or extra runs"


def test_a_missing_dof_and_a_changed_sample_count_fail() -> None:
    m = copy.deepcopy(RUNS[0].metrics)
    del m["rms_error"]["arm1_j1"]
    m["samples"] = 100
    result = check(_baseline(), [StoredRun(RUNS[0].path, m, RUNS[0].provenance), *RUNS[1:]])
    assert [(d.metric, d.dof, d.now) for d in result.drifts] == [("rms_error", "arm1_j1", None), ("samples", "", 100)]


def test_a_changed_scenario_hash_is_named_as_the_likely_cause() -> None:
    changed = _moved(_run("a", "ctc", sha="s2"), "rms_error", "base_x", 2.0)
    same = _moved(RUNS[1], "rms_error", "base_x", 2.0)
    result = check(_baseline(), [changed, same, RUNS[2]])
    assert "its scenario changed since the baseline (sha256 s1 -> s2): the likely cause" in result.runs[0].cause()
    assert "same scenario as the baseline: the code or the environment" in result.runs[1].cause()
    assert result.runs[2].cause() is None


def test_junit_has_one_case_per_run_and_one_failure_per_drifted_run() -> None:
    runs = [_moved(_moved(RUNS[0], "rms_error", "base_x", 2.0), "rms_input", "arm1_j1", 2.0), RUNS[1]]
    root = ET.fromstring(render_junit(check(_baseline(), [*runs, _run("c", "ctc")])))
    cases = root.findall("./testsuite/testcase")
    assert [c.get("name") for c in cases] == ["a/ctc", "a/smc", "b/ctc", "c/ctc"]
    failing = [c.get("name") for c in cases if c.find("failure") is not None]
    assert failing == ["a/ctc", "b/ctc", "c/ctc"]  # two drifts of a/ctc: one failing case
    assert root.find("testsuite").get("failures") == "3"
    assert "rms_error.base_x" in cases[0].find("failure").get("message")


def test_markdown_and_json_name_the_drifted_cells() -> None:
    result = check(_baseline(), [_moved(RUNS[0], "peak_error", "arm1_j1", 1.5), *RUNS[1:]])
    text = render_markdown(result)
    assert "### spacectl check: FAILED" in text
    assert "| a/ctc | peak_error | arm1_j1 | 6.000000e-05 | 9.000000e-05 | +5.00e-01 | rtol 1e-06, atol 1e-12 |" in text
    doc = json.loads(render_json(result))
    assert doc["passed"] is False
    assert doc["runs"][0]["drifts"] == [
        {
            "metric": "peak_error",
            "dof": "arm1_j1",
            "baseline": 6e-05,
            "now": pytest.approx(9e-05),
            "relative_change": pytest.approx(0.5),
            "tolerance": "rtol 1e-06, atol 1e-12",
        }
    ]
    assert render_markdown(check(_baseline(), RUNS)).splitlines()[0] == "### spacectl check: passed"


def test_runs_given_twice_are_refused() -> None:
    with pytest.raises(ValueError, match="given twice"):
        make_baseline([RUNS[0], RUNS[0]], Tolerances(), "why")
    with pytest.raises(ValueError, match="given twice"):
        check(_baseline(), [RUNS[0], RUNS[0]])
