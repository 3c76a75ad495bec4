"""`spacectl run` and `spacectl compare` through the real CLI (in-process and the installed script)."""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
from pathlib import Path

import pytest
from support.cli import Cli, Ran

from spacectl.cli.progress import LOADING_NOTE
from spacectl.sim.metrics import INDICATORS
from spacectl.store.runs import RUN_FILES, iter_runs, read_metrics, read_run

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"
CASE_A, CASE_B, CASE_A_1MS = PAPER / "case_a.yaml", PAPER / "case_b.yaml", PAPER / "case_a_ctc_1ms.yaml"
PER_DOF = ("rms_error", "rms_input", "peak_error", "final_error")


def snapshot(root: Path) -> dict[str, tuple[int, bytes]]:
    return {str(p.relative_to(root)): (p.stat().st_mtime_ns, p.read_bytes()) for p in root.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def paper_store(cli: Cli, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Ran, Ran]:
    """case_a and case_b with tde_smc (exit 0), then the diverging case_a_ctc_1ms (exit 1), in one store."""
    root = tmp_path_factory.mktemp("store") / "runs"
    ok = cli("run", CASE_A, CASE_B, "-c", "tde_smc", "--out", root)
    diverged = cli("run", CASE_A_1MS, "--out", root)
    return root, ok, diverged


@pytest.mark.slow
def test_run_writes_the_four_files(paper_store: tuple[Path, Ran, Ran]) -> None:
    root, ok, _ = paper_store
    assert ok.exit_code == 0, ok.output
    progress = [line for line in ok.stderr.splitlines() if "kernels" not in line]  # piped: a line per run
    assert sorted(line.split(": ok in ")[0] for line in progress) == ["case_a/tde_smc", "case_b/tde_smc"], ok.stderr
    for scenario in ("case_a", "case_b"):
        path = root / scenario / "tde_smc"
        assert sorted(p.name for p in path.iterdir()) == sorted(RUN_FILES)
        m = read_metrics(path)
        assert list(m) == [
            "scenario",
            "controller",
            "status",
            "diverged_at",
            *PER_DOF,
            "momentum_drift",
            "samples",
            "period",
            "substeps",
            *(i.name for i in INDICATORS[4:] if not i.optional),
            "chattering_hz",
            "settled_after",
        ]
        assert (m["scenario"], m["controller"], m["status"], m["diverged_at"]) == (scenario, "tde_smc", "ok", None)
        assert m["samples"] == 10001 and m["period"] == 0.001
        for key in PER_DOF:
            assert list(m[key])[:3] == ["base_x", "base_y", "base_yaw"] and len(m[key]) == 9
        prov = read_run(path).provenance
        assert all(isinstance(a, str) for a in prov["command"]) and len(prov["scenario_sha256"]) == 64
        assert "tde_smc" in ok.stdout and str(path) in ok.stdout  # the summary table
    assert sorted(p.name for p in root.iterdir()) == ["case_a", "case_a_ctc_1ms", "case_b"]


@pytest.mark.slow
def test_diverged_run(paper_store: tuple[Path, Ran, Ran]) -> None:
    root, _, diverged = paper_store
    assert diverged.exit_code == 1, diverged.output
    assert "Traceback" not in diverged.output and "diverged" in diverged.stdout
    m = read_metrics(root / "case_a_ctc_1ms" / "ctc")
    assert m["status"] == "diverged" and 0.0 < m["diverged_at"] < 1.0
    assert all(m[k] is None for k in (*PER_DOF, "momentum_drift"))


@pytest.mark.slow
@pytest.mark.parametrize("quiet", [(), ("-q",)], ids=["", "quiet"])
def test_existing_run_is_an_error_and_untouched(cli: Cli, paper_store: tuple[Path, Ran, Ran], quiet: tuple) -> None:
    """-q silences progress and the summary, never the reason a run was not made."""
    root, _, _ = paper_store
    before = snapshot(root)
    again = cli("run", CASE_A, "-c", "tde_smc", "--out", root, *quiet)
    assert again.exit_code == 3  # a run already stored, nothing else wrong
    assert again.stderr.strip() == f"error: case_a/tde_smc: {root / 'case_a' / 'tde_smc'} exists, use --force"
    assert "Traceback" not in again.output
    assert snapshot(root) == before


@pytest.mark.slow
def test_force_replaces(cli: Cli, paper_store: tuple[Path, Ran, Ran], tmp_path: Path) -> None:
    root = tmp_path / "runs"
    shutil.copytree(paper_store[0] / "case_a", root / "case_a")
    path = root / "case_a" / "tde_smc"
    before = read_run(path)
    inode = path.stat().st_ino
    forced = cli("run", CASE_A, "-c", "tde_smc", "--out", root, "--force", "--quiet")
    assert forced.exit_code == 0, forced.output
    assert forced.output == ""
    after = read_run(path)
    assert path.stat().st_ino != inode and after.provenance["started_at"] != before.provenance["started_at"]
    assert after.metrics == before.metrics  # deterministic
    assert sorted(p.name for p in path.parent.iterdir()) == ["tde_smc"]


@pytest.mark.slow
def test_jobs_give_bit_identical_metrics(cli: Cli, paper_store: tuple[Path, Ran, Ran], tmp_path: Path) -> None:
    root = tmp_path / "runs"
    parallel = cli("run", CASE_A, CASE_B, "-c", "tde_smc", "--out", root, "--jobs", "2")
    assert parallel.exit_code == 0, parallel.output
    for scenario in ("case_a", "case_b"):
        one = (paper_store[0] / scenario / "tde_smc" / "metrics.json").read_bytes()
        two = (root / scenario / "tde_smc" / "metrics.json").read_bytes()
        assert one == two


@pytest.mark.slow
def test_compare_json_and_csv_equal_the_metrics_files(cli: Cli, paper_store: tuple[Path, Ran, Ran]) -> None:
    root, _, _ = paper_store
    files = {(r.scenario, r.controller): r.metrics for r in iter_runs(root)}
    assert len(files) == 3
    for metric in PER_DOF:
        result = cli("compare", root, "--metric", metric, "--format", "json")
        assert result.exit_code == 0, result.output
        doc = json.loads(result.stdout)
        assert doc["metric"] == metric and doc["dofs"][0] == "base_x"
        rows = {(r["scenario"], r["controller"]): r for r in doc["runs"]}
        assert rows.keys() == files.keys()
        for key, row in rows.items():
            assert row["values"] == files[key][metric] and row["status"] == files[key]["status"]
            assert row["diverged_at"] == files[key]["diverged_at"]

        result = cli("compare", root, "--metric", metric, "--format", "csv")
        assert result.exit_code == 0, result.output
        table = list(csv.DictReader(io.StringIO(result.stdout)))
        assert len(table) == 3
        for row in table:
            values = files[(row["scenario"], row["controller"])][metric]
            if values is None:
                assert row["status"] == "diverged" and float(row["diverged_at"]) > 0.0
                assert all(row[d] == "" for d in doc["dofs"])
            else:
                assert {d: float(row[d]) for d in values} == values


@pytest.mark.slow
def test_compare_table_markdown_and_reference(cli: Cli, paper_store: tuple[Path, Ran, Ran]) -> None:
    root, _, _ = paper_store
    a = read_metrics(root / "case_a" / "tde_smc")["rms_error"]
    b = read_metrics(root / "case_b" / "tde_smc")["rms_error"]
    t_div = read_metrics(root / "case_a_ctc_1ms" / "ctc")["diverged_at"]

    table = cli("compare", root)
    assert table.exit_code == 0, table.output
    assert f"{a['base_x']:.2e}" in table.stdout and f"diverged at t = {t_div:.4g} s" in table.stdout
    assert "*" not in table.stdout.split("\n", 1)[1]  # one run per scenario: nothing to mark
    best_x = min(a["base_x"], b["base_x"])

    md = cli("compare", root / "case_a" / "tde_smc", root / "case_b", "--format", "markdown")
    assert md.exit_code == 0, md.output
    lines = [line for line in md.stdout.splitlines() if line.startswith("| case_")]
    assert [line.split(" | ")[:2] for line in lines] == [["| case_a", "tde_smc"], ["| case_b", "tde_smc"]]
    cells = {line.split(" | ")[0][2:]: line.split(" | ")[3] for line in lines}  # base_x
    assert cells == {"case_a": f"{a['base_x']:.2e}", "case_b": f"{b['base_x']:.2e}"}  # other scenarios: unmarked
    assert f"{best_x:.2e}" in cells.values()

    ref = cli("compare", root, "--reference", root / "case_a" / "tde_smc", "--format", "json")
    assert ref.exit_code == 0, ref.output
    rows = {r["scenario"]: r for r in json.loads(ref.stdout)["runs"]}
    assert rows["case_b"]["ratio"] == {d: b[d] / a[d] for d in a}
    assert set(rows["case_a"]["ratio"].values()) == {1.0} and rows["case_a_ctc_1ms"]["ratio"] is None
    bad_ref = cli("compare", root, "--reference", root / "case_a_ctc_1ms" / "ctc")
    assert bad_ref.exit_code == 2 and "diverged" in bad_ref.stderr
    missing = cli("compare", root / "nope")
    assert missing.exit_code == 2 and missing.stderr.startswith("error: ") and "Traceback" not in missing.output


@pytest.mark.slow
def test_compare_marks_the_best_within_a_scenario_and_fits_100_columns(
    cli: Cli, paper_store: tuple[Path, Ran, Ran], tmp_path: Path
) -> None:
    root = tmp_path / "runs"
    shutil.copytree(paper_store[0], root)
    assert cli("run", CASE_A, "-c", "ctc_smc", "--out", root, "--quiet").exit_code == 0
    tde, smc = (read_metrics(root / "case_a" / c) for c in ("tde_smc", "ctc_smc"))
    md = cli("compare", root, "--format", "markdown")
    cells = [x.strip("| ").split(" | ") for x in md.stdout.splitlines() if x.startswith("| case_")]
    lines = {(c[0], c[1]): c for c in cells}
    for k, dof in enumerate(tde["rms_error"]):
        best = min(tde["rms_error"][dof], smc["rms_error"][dof])
        for ctrl, m in (("tde_smc", tde), ("ctc_smc", smc)):
            cell = lines[("case_a", ctrl)][3 + k]
            value = m["rms_error"][dof]
            assert cell == (f"**{value:.2e}**" if value == best else f"{value:.2e}")
        assert (
            lines[("case_b", "tde_smc")][3 + k] == f"{read_metrics(root / 'case_b' / 'tde_smc')['rms_error'][dof]:.2e}"
        )
    assert "best per DOF among the runs of one scenario" in md.stdout and "base_x [m]" in md.stdout
    inputs = cli("compare", root, "--metric", "rms_input", "--format", "markdown")
    assert "smallest per DOF" in inputs.stdout and "best" not in inputs.stdout and "base_yaw [N m]" in inputs.stdout
    assert "smallest" in json.loads(cli("compare", root, "--metric", "rms_input", "--format", "json").stdout)

    narrow = cli("compare", root, env={"COLUMNS": "100"})
    assert narrow.exit_code == 0, narrow.output
    assert max(len(line) for line in narrow.stdout.splitlines()) <= 100
    tokens = set(narrow.stdout.replace("│", " ").split())
    for m in (tde, smc):
        for dof, value in m["rms_error"].items():
            assert f"{value:.2e}" in tokens or f"{value:.2e}*" in tokens  # never split mid-number
            assert f"{dof} [{'m' if dof in ('base_x', 'base_y') else 'rad'}]" in narrow.stdout
    assert "diverged" in narrow.stdout


def test_invalid_input_writes_nothing(cli: Cli, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    text = CASE_A.read_text().replace("robot: ../robots/", f"robot: {REPO}/scenarios/robots/")
    bad.write_text(text.replace("max_error: 1.0", "max_error: -1.0").replace("name: case_a", "name: bad"))
    out = tmp_path / "runs"
    result = cli("run", CASE_A, bad, "--out", out)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"{bad}:") and "max_error" in result.stderr and "Traceback" not in result.output
    assert not out.exists()

    unknown = cli("run", CASE_A, "-c", "tde_smc", "-c", "nope", "--out", out)
    assert unknown.exit_code == 2
    assert len(unknown.stderr.splitlines()) == 1 and "unknown controller 'nope'" in unknown.stderr
    assert not out.exists()


@pytest.mark.slow
def test_installed_script_end_to_end(cli: Cli, tmp_path: Path) -> None:
    """The console script end to end: a diverged run exits 1 and is stored as diverged, with its command.
    (A kill at any moment of a write is covered step by step in tests/test_store.py, and a real SIGKILL of a
    sweep's process tree in tests/test_sweep.py.)"""
    env = {**os.environ, "COLUMNS": "200"}
    root = tmp_path / "runs"
    done = cli.process("run", CASE_A_1MS, "--out", root, env=env)
    assert done.exit_code == 1 and "Traceback" not in done.stderr, done.stderr
    assert "diverged" in done.stdout and read_metrics(root / "case_a_ctc_1ms" / "ctc")["status"] == "diverged"
    command = read_run(root / "case_a_ctc_1ms" / "ctc").provenance["command"]
    assert command == [str(cli.script), "run", str(CASE_A_1MS), "--out", str(root)]


def test_report_of_a_missing_or_empty_store_is_bad_input(cli: Cli, tmp_path: Path) -> None:
    for target, message in ((tmp_path / "nope", "nope"), (tmp_path, "no runs found")):
        result = cli("report", target, "-o", tmp_path / "r.html")
        assert result.exit_code == 2, result.output
        assert message in result.output and "Traceback" not in result.output
        assert not (tmp_path / "r.html").exists()


def test_run_into_a_file_is_bad_input(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "a_file"
    out.write_text("")
    result = cli("run", CASE_A, "-c", "tde_smc", "--out", out)
    assert result.exit_code == 2 and "is not a directory" in result.output
    assert out.read_text() == ""


def test_show_refuses_a_scenario_that_would_not_run(cli: Cli, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"name: bad\nextends: {CASE_A}\ncontrollers: {{ctc: {{kp: [1.0, 2.0]}}}}\n")
    out = tmp_path / "shown.yaml"
    result = cli("show", bad, "-o", out)
    assert result.exit_code == 2 and "controllers.ctc.kp" in result.output
    assert not out.exists()


@pytest.mark.slow
def test_progress_names_the_kernel_phase_and_quiet_is_silent(cli: Cli, tmp_path: Path) -> None:
    """In a new process the first run says it loads (or compiles) the kernels, on stderr even when piped."""
    short = tmp_path / "short.yaml"
    short.write_text(f"extends: {CASE_A}\nsimulation: {{duration: 0.05}}\ntrajectory: {{duration: 0.05}}\n")
    shown = cli.process("run", short, "-c", "tde_smc", "--out", tmp_path / "a")
    assert shown.exit_code == 0, shown.stderr
    lines = shown.stderr.splitlines()
    assert lines[0] == LOADING_NOTE or lines[0].startswith("spacectl: compiling "), lines  # cold: test_progress.py
    assert lines[-1].startswith("case_a/tde_smc: ok in "), lines
    quiet = cli.process("run", short, "-c", "tde_smc", "--out", tmp_path / "b", "--quiet")
    assert (quiet.exit_code, quiet.stdout, quiet.stderr) == (0, "", "")


def test_run_below_a_file_is_bad_input_before_simulating(cli: Cli, tmp_path: Path) -> None:
    """--out FILE/sub cannot be created: said at once, exit 2, nothing run (it used to simulate first)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    result = cli("run", CASE_A, "--out", blocker / "sub" / "runs")
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == f"error: --out {blocker / 'sub' / 'runs'}: {blocker} is a file, not a directory"
    assert "ok in" not in result.stderr  # nothing was simulated
