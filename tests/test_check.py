"""spacectl.views.check: tolerances, the comparison of runs with a baseline, the drift rows and renderers."""

from __future__ import annotations

import atexit
import copy
import json
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest

from spacectl.files.errors import SpacectlFileError
from spacectl.files.yamlio import dump_yaml
from spacectl.store.runs import StoredRun
from spacectl.views.baseline import Size, byte_limit, dump_baseline, read_baseline
from spacectl.views.check import (
    Baseline,
    Tolerances,
    baseline_from_document,
    check,
    drift_cells,
    field_changes,
    make_baseline,
    render_json,
    render_junit,
    render_markdown,
    render_text,
)

DOFS = ("base_x", "arm1_j1")
_ROOT = Path(tempfile.mkdtemp(prefix="spacectl-test-check-"))  # the runs' scenario.yaml files
atexit.register(shutil.rmtree, _ROOT, True)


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


def _document(scenario: str, sha: str) -> dict[str, Any]:
    """The resolved scenario of hash ``sha``: s1 the first, s2 one gain changed, s3 a field more."""
    gain = {"s2": 0.6}.get(sha, 0.5)
    doc = {"name": scenario, "controllers": {"ctc": {"type": "ctc", "gain": [gain, 0.5]}}, "sim": {"dt": 0.001}}
    if sha == "s3":
        doc["sim"]["substeps"] = 4
    return doc


def _run(scenario: str, controller: str, sha: str = "s1", **kw: Any) -> StoredRun:
    prov = {"spacectl_version": "0.1.0", "git_commit": "c0ffee", "scenario_sha256": sha, "robot_sha256": "r"}
    path = _ROOT / sha / scenario / controller
    path.mkdir(parents=True, exist_ok=True)
    (path / "scenario.yaml").write_text(dump_yaml(_document(scenario, sha)), encoding="utf-8")
    (path / "provenance.json").write_text(json.dumps(prov), encoding="utf-8")  # the write its scenario is of
    return StoredRun(path, _metrics(scenario, controller, **kw), prov)


RUNS = [_run("a", "ctc"), _run("a", "smc"), _run("b", "ctc", status="diverged")]


def _baseline(tolerances: Tolerances | None = None, runs: list[StoredRun] = RUNS) -> Baseline:
    return baseline_from_document(make_baseline(runs, tolerances or Tolerances(), "test"))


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
        assert [(d.run, d.metric, d.dof) for d in result.drifts] == [
            (runs[run].path.relative_to(_ROOT / "s1").as_posix(), metric, dof)
        ]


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


def test_the_cause_names_the_fields_of_the_scenario_that_changed() -> None:
    changed = _moved(_run("a", "ctc", sha="s2"), "rms_error", "base_x", 2.0)
    same = _moved(RUNS[1], "rms_error", "base_x", 2.0)
    result = check(_baseline(), [changed, same, RUNS[2]])
    assert result.runs[0].cause() == "a/ctc: scenario changed: controllers.ctc.gain.0 0.5 -> 0.6; 1 value moved"
    assert result.runs[1].cause().startswith("a/smc: same scenario, so the code or the environment moved it")
    assert result.runs[2].cause() is None
    added = check(_baseline(), [_moved(_run("a", "ctc", sha="s3"), "rms_error", "base_x", 2.0), *RUNS[1:]])
    assert "scenario changed: sim.substeps (absent) -> 4" in added.runs[0].cause()
    text = render_text(result)
    assert text.splitlines()[0] == result.runs[0].cause()  # the cause first, the table after
    assert text.splitlines()[-1].startswith("FAIL: 2 of 3 runs differ")


def test_a_baseline_without_its_scenarios_still_says_the_hash_changed() -> None:
    document = make_baseline(RUNS, Tolerances(), "test")
    old = baseline_from_document(_format1(document))
    assert old.format == 1
    result = check(old, [_moved(_run("a", "ctc", sha="s2"), "rms_error", "base_x", 2.0), *RUNS[1:]])
    assert (
        result.runs[0]
        .cause()
        .startswith("a/ctc: scenario changed (sha256 s1 -> s2; which fields: the baseline holds no copy")
    )


def test_a_format_1_file_is_still_read(tmp_path: Path) -> None:
    path = tmp_path / "old.json"
    path.write_text(json.dumps(_format1(make_baseline(RUNS, Tolerances(), "old")), indent=2), encoding="utf-8")
    old = read_baseline(path)
    assert (old.format, list(old.runs)) == (1, ["a/ctc", "a/smc", "b/ctc"])
    assert check(old, RUNS).passed
    text = path.read_text(encoding="utf-8").replace('"dofs": {}', '"dofs": {"base_q": {"rtol": 1.0}}', 1)
    path.write_text(text, encoding="utf-8")
    [problem] = _problems(path)
    assert ": tolerances.dofs.base_q: no DOF 'base_q' in any run" in problem


def _format1(document: dict[str, Any]) -> dict[str, Any]:
    """A format-2 document as the format-1 file of the same runs (what baselines/paper.json first was)."""
    base = baseline_from_document(document)
    runs = {}
    for label, run in base.runs.items():
        runs[label] = {
            "status": run.status,
            "diverged_at": run.diverged_at,
            "samples": run.samples,
            "metrics": run.metrics,
            "provenance": run.provenance.model_dump(),
        }
    return {"format": 1, "why": document["why"], "tolerances": document["tolerances"], "runs": runs}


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


# -- the format: a compact layout whose reader's limits follow its declared size --------------------------

NINE = ("base_x", "base_y", "base_yaw", "arm1_j1", "arm1_j2", "arm1_j3", "arm2_j1", "arm2_j2", "arm2_j3")


def _many(n: int) -> list[StoredRun]:
    """n runs of 9 DOFs over 5 scenarios, their values all different (a store of a sweep, in memory)."""
    out = []
    for i in range(n):  # the first run of each scenario has its scenario.yaml (the only one read)
        sha = f"s{i % 5 + 1}"
        run = (
            _run(f"s{i:05d}", "ctc", sha=sha)
            if i < 5
            else StoredRun(_ROOT / sha / f"s{i:05d}" / "ctc", {}, out[0].provenance | {"scenario_sha256": sha})
        )
        m = copy.deepcopy(out[0].metrics if out else run.metrics)
        for metric in ("rms_error", "rms_input", "peak_error", "final_error"):
            m[metric] = {d: (i + 1) * (j + 1) * 1.000001e-5 for j, d in enumerate(NINE)}
        out.append(StoredRun(run.path, m, run.provenance))
    return out


def test_five_thousand_runs_write_read_and_pass(tmp_path: Path) -> None:
    runs = _many(5000)
    document = make_baseline(runs, Tolerances(), "many")
    path = tmp_path / "many.json"
    path.write_text(dump_baseline(document), encoding="utf-8")
    assert path.stat().st_size > 1 << 20  # more than format 1's reader could ever take
    # the scenarios differ in their name (all four), one gain (s2), one field more (s3)
    assert document["size"] == {"runs": 5000, "values": 5000 * (4 * 9 + 2), "scenarios": 5, "fields": 6}
    assert len(document["layouts"]) == 1 and len(document["provenance"]) == 1
    baseline = read_baseline(path)
    assert len(baseline.runs) == 5000
    assert check(baseline, runs).passed
    moved = _moved(runs[4321], "rms_input", "arm2_j3", 1.01)
    result = check(baseline, [*runs[:4321], moved, *runs[4322:]])
    assert [(d.run, d.metric, d.dof) for d in result.drifts] == [("s04321/ctc", "rms_input", "arm2_j3")]


def _written(tmp_path: Path, document: dict[str, Any], text: str | None = None) -> Path:
    path = tmp_path / "b.json"
    path.write_text(dump_baseline(document) if text is None else text, encoding="utf-8")
    return path


def _problems(path: Path) -> list[str]:
    with pytest.raises(SpacectlFileError) as info:
        read_baseline(path)
    return [str(p) for p in info.value.problems]


def test_the_reader_takes_what_the_declared_size_allows_and_no_more(tmp_path: Path) -> None:
    document = make_baseline(RUNS, Tolerances(), "x" * (9 << 20))  # 9 MiB of why for 3 runs
    [problem] = _problems(_written(tmp_path, document))
    assert problem == f"{tmp_path / 'b.json'}:1:1: <root>: file too large (limit 8 MiB)"
    assert byte_limit(Size(runs=100_000, values=3_800_000, scenarios=100_000, fields=200_000)) < 2 << 30
    document["why"] = "x"
    text = dump_baseline(document).replace('"format": 2,\n  "size"', '"why0": 1,\n  "format": 2,\n  "size"')
    big = '{"pad": "' + "x" * (2 << 20) + '", ' + text[1:]
    [problem] = _problems(_written(tmp_path, document, big))  # no size first: format 1's limit
    assert problem.endswith(
        "<root>: file too large (limit 1 MiB for a baseline that does not begin with its format 2 and size, "
        "as spacectl baseline writes it)"
    )


def test_declared_counts_and_references_are_checked(tmp_path: Path) -> None:
    document = make_baseline(RUNS, Tolerances(), "x")
    document["size"]["runs"] = 4
    document["runs"][1][5] = 7  # no such provenance record
    document["runs"][0][7] = document["runs"][0][7][:1]  # one rms_error for two DOFs
    document["tolerances"]["dofs"] = {"base_q": {"rtol": 1.0}}
    problems = _problems(_written(tmp_path, document))
    fields = [p.split(": ")[1] for p in problems]
    assert fields == ["size.runs", "size.values", "tolerances.dofs.base_q", "runs.0.7", "runs.1.5"]
    assert "no DOF 'base_q' in any run (it has angular, arm1_j1, base_x, linear)" in problems[2]
    assert "run a/ctc: rms_error needs 2 values (got 1)" in problems[3]


def test_the_text_output_is_compact_at_100_columns() -> None:
    dofs = [f"link_{i:03d}_with_a_long_name_j" for i in range(25)]
    run = _run("a_scenario_with_a_rather_long_name", "tde_smc_variant")

    def moved(scale: float) -> dict[str, Any]:
        m = copy.deepcopy(run.metrics)
        for metric in ("rms_error", "rms_input", "peak_error", "final_error"):
            m[metric] = {d: (i + 1) * scale for i, d in enumerate(dofs)}
        return m

    base = StoredRun(run.path, moved(1.0), run.provenance)
    now = StoredRun(run.path, moved(1.5), run.provenance)
    text = render_text(check(_baseline(runs=[base]), [now]))
    lines = text.splitlines()
    assert max(map(len, lines)) <= 100
    assert len(lines) < 15  # 100 values moved: the worst 5, then how many more
    assert "  (and 95 more values of a_scenario_with_a_rather_long_name/tde_smc_variant)" in lines
    assert " ".join(lines[:2]).endswith("100 values moved")


def test_junit_holds_hostile_names_as_visible_escapes() -> None:
    hostile = "arm1_j1\x1b[2J\x00\x08\ud800\ufffe"
    m = copy.deepcopy(RUNS[0].metrics)
    for metric in ("rms_error", "rms_input", "peak_error", "final_error"):
        m[metric] = {hostile if d == "arm1_j1" else d: v for d, v in m[metric].items()}
    result = check(_baseline(), [StoredRun(RUNS[0].path, m, RUNS[0].provenance), *RUNS[1:]], name="b\x01.json")
    root = ET.fromstring(render_junit(result))
    text = " ".join(root.itertext()) + " ".join(f.get("message") for f in root.iter("failure"))
    assert "arm1_j1\\x1b[2J\\x00\\x08\\ud800\\ufffe" in text
    assert root.find("./testsuite/properties/property").get("value") == "b\\x01.json"
    assert "\x1b" not in render_text(result) and "\x1b" not in render_markdown(result)


def test_changed_values_come_first_and_a_section_removed_whole_is_one_change() -> None:
    """A sweep that leaves two controllers out and changes a gain: the gain first, each removed controller
    once with its count, a single removed or added field as itself."""
    then = {
        ("controllers", "ctc", "type"): "ctc",
        ("controllers", "ctc", "kp", 0): 1.0,
        ("controllers", "ctc", "kp", 1): 2.0,
        ("controllers", "tde_smc", "gain", 0): 0.5,
        ("controllers", "tde_smc", "lambda"): 6.0,
        ("simulation", "substeps"): 4,
    }
    now = {("controllers", "tde_smc", "gain", 0): 0.6, ("controllers", "tde_smc", "lambda"): 6.0, ("sim", "x"): 1}
    assert [str(c) for c in field_changes(then, now)] == [
        "controllers.tde_smc.gain.0 0.5 -> 0.6",
        "controllers.ctc (3 fields) -> (absent)",
        "simulation.substeps 4 -> (absent)",
        "sim.x (absent) -> 1",
    ]
