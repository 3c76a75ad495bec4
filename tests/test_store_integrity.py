"""A store that cannot lie (issue 11 item 4), through the CLI: every broken run is named by path with the
reason, the other runs are still compared, the exit status is 2 unless --skip-broken, JSON is strict, and
the leftovers of dead writers are removed at the next write. Small stores of synthetic runs keep it fast."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from support.cli import Cli, Ran
from support.fake_runs import DOC, dead_pid, fake_run, prov

from spacectl.store import runs as store
from spacectl.store.runs import METRICS_FILE, PROVENANCE_FILE, TIMESERIES_FILE, find_runs, scan_runs, write_run
from spacectl.store.sweep import sweep_fingerprint

CONTROLLERS = ("ctc", "ctc_smc", "tde_smc")


def strict_json(text: str) -> object:
    def refuse(token: str) -> None:
        raise AssertionError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


@pytest.fixture
def root(tmp_path: Path) -> Path:
    """A store of three sound runs of one scenario, ``runs/synthetic/{ctc, ctc_smc, tde_smc}``."""
    out = tmp_path / "runs"
    for controller in CONTROLLERS:
        write_run(out, "synthetic", controller, fake_run(), DOC, prov())
    return out


def edit_metrics(run: Path, **changes: object) -> None:
    doc = json.loads((run / METRICS_FILE).read_text())
    doc.update(changes)
    (run / METRICS_FILE).write_text(json.dumps(doc, indent=2))


def stderr_lines(result: Ran) -> list[str]:
    return result.stderr.splitlines()


# -- one case per way a store lies --------------------------------------------------------------------


def _identity(run: Path) -> str:
    edit_metrics(run, controller="tde_smc")  # an edited file that would replace another run in the table
    return 'controller: "tde_smc" disagrees with the run\'s place in the store (synthetic/ctc)'


def _missing(run: Path) -> str:
    (run / PROVENANCE_FILE).unlink()
    return "missing (the run is incomplete)"


def _nan(run: Path) -> str:
    text = (run / METRICS_FILE).read_text()
    (run / METRICS_FILE).write_text(re.sub(r'("base_y": )[^,\n]+', r"\1NaN", text, count=1))
    return "invalid JSON: NaN is not a JSON number (a stored value is not finite)"


def _infinity(run: Path) -> str:
    text = (run / METRICS_FILE).read_text()
    (run / METRICS_FILE).write_text(text.replace('"samples": 40', '"samples": -Infinity'))
    return "invalid JSON: -Infinity is not a JSON number (a stored value is not finite)"


def _negative(run: Path) -> str:
    doc = json.loads((run / METRICS_FILE).read_text())
    edit_metrics(run, rms_error={**doc["rms_error"], "arm1_j1": -1e-9})
    return "rms_error.arm1_j1: must be finite and non-negative (got -1e-09)"


def _ok_without_numbers(run: Path) -> str:
    edit_metrics(run, rms_error=None)
    return "rms_error: must be a non-empty object of numbers for an ok run"


def _diverged_with_numbers(run: Path) -> str:
    edit_metrics(run, status="diverged", diverged_at=0.02)
    return "rms_error: status diverged disagrees with stored numbers (a diverged run has null)"


def _ok_with_a_time(run: Path) -> str:
    edit_metrics(run, diverged_at=0.5)
    return "diverged_at: status ok disagrees with a divergence time (0.5)"


def _truncated(run: Path) -> str:
    text = (run / METRICS_FILE).read_text()
    (run / METRICS_FILE).write_text(text[: text.index('"rms_input"')])
    return "invalid JSON: Expecting property name enclosed in double quotes"


CASES = {
    "identity": (_identity, METRICS_FILE),
    "missing file": (_missing, PROVENANCE_FILE),
    "NaN": (_nan, METRICS_FILE),
    "Infinity": (_infinity, METRICS_FILE),
    "negative": (_negative, METRICS_FILE),
    "ok without numbers": (_ok_without_numbers, METRICS_FILE),
    "diverged with numbers": (_diverged_with_numbers, METRICS_FILE),
    "ok with a time": (_ok_with_a_time, METRICS_FILE),
    "truncated": (_truncated, METRICS_FILE),
}


@pytest.mark.parametrize("case", CASES)
def test_compare_names_the_broken_run_and_compares_the_others(cli: Cli, root: Path, case: str) -> None:
    breaks, file = CASES[case]
    victim = root / "synthetic" / "ctc"
    reason = breaks(victim)
    result = cli("compare", root, "--format", "json")
    assert result.exit_code == 2, result.output
    (line,) = stderr_lines(result)
    assert line.startswith(f"error: {victim / file}") and line.endswith(reason), line
    if case in ("NaN", "Infinity", "truncated"):  # strict JSON is located at its line and column
        assert re.match(rf"error: {re.escape(str(victim / file))}:\d+:\d+: ", line), line
    doc = strict_json(result.stdout)
    assert [r["controller"] for r in doc["runs"]] == ["ctc_smc", "tde_smc"]  # the others, still compared
    skipped = cli("compare", root, "--skip-broken", "--format", "json")
    assert skipped.exit_code == 0, skipped.output
    assert stderr_lines(skipped) == [line.replace("error: ", "skipped: ", 1)]
    assert skipped.stdout == result.stdout


def test_every_broken_run_is_listed_once_in_one_pass(cli: Cli, root: Path) -> None:
    _identity(root / "synthetic" / "ctc")
    _nan(root / "synthetic" / "tde_smc")
    result = cli("compare", root)
    assert result.exit_code == 2
    assert [line.split(": ")[1].split("/")[-2] for line in stderr_lines(result)] == ["ctc", "tde_smc"]
    assert "ctc_smc" in result.stdout and "Traceback" not in result.output


def test_only_broken_runs_give_no_table_and_exit_2(cli: Cli, root: Path) -> None:
    victim = root / "synthetic" / "ctc"
    _missing(victim)
    result = cli("compare", victim)
    assert (result.exit_code, result.stdout) == (2, "")
    assert stderr_lines(result) == [f"error: {victim / PROVENANCE_FILE}: missing (the run is incomplete)"]


def test_a_broken_reference_is_an_error(cli: Cli, root: Path) -> None:
    _nan(root / "synthetic" / "ctc")
    result = cli("compare", root / "synthetic" / "tde_smc", "--reference", root / "synthetic" / "ctc")
    assert result.exit_code == 2 and result.stdout == ""
    (line,) = stderr_lines(result)
    assert line.startswith(f"error: --reference: {root / 'synthetic' / 'ctc' / METRICS_FILE}:")


def test_a_copied_run_keeps_its_place_as_its_name(root: Path, tmp_path: Path) -> None:
    """A run directory moved under another name is that name's run only if its metrics agree."""
    moved = (root / "synthetic" / "ctc").rename(root / "synthetic" / "impostor")
    (broken,) = scan_runs(root).broken
    assert broken.path == moved and "disagrees with the run's place in the store (synthetic/impostor)" in str(broken)
    assert [r.controller for r in find_runs(root, skip_broken=True)] == ["ctc_smc", "tde_smc"]


def test_json_output_is_strict_even_for_extreme_ratios(cli: Cli, tmp_path: Path) -> None:
    out = tmp_path / "runs"
    tiny, huge = fake_run(), fake_run()
    object.__setattr__(tiny, "e", tiny.e * 1e-300)
    object.__setattr__(huge, "e", huge.e * 1e150)
    write_run(out, "synthetic", "tiny", tiny, DOC, prov())
    write_run(out, "synthetic", "huge", huge, DOC, prov())
    result = cli("compare", out, "--format", "json", "--reference", out / "synthetic" / "tiny")
    assert result.exit_code == 0, result.output
    doc = strict_json(result.stdout)
    ratios = {r["controller"]: r["ratio"] for r in doc["runs"]}  # type: ignore[index]
    assert set(ratios["huge"].values()) == {None}  # 1e150 / 1e-300 is no float: n/a, never Infinity


# -- report, check, baseline -----------------------------------------------------------------------------


@pytest.mark.slow
def test_report_writes_nothing_for_a_broken_store_unless_skip_broken(cli: Cli, root: Path, tmp_path: Path) -> None:
    victim = root / "synthetic" / "ctc"
    reason = _identity(victim)
    out = tmp_path / "r.md"
    result = cli("report", root, "-o", out)
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert stderr_lines(result) == [f"error: {victim / METRICS_FILE}: {reason}"]
    assert not out.exists() and not (tmp_path / "r_figures").exists()
    skipped = cli("report", root, "-o", out, "--skip-broken")
    assert skipped.exit_code == 0, skipped.output
    assert stderr_lines(skipped) == [f"skipped: {victim / METRICS_FILE}: {reason}"]
    text = out.read_text()
    assert f"Not reported, the run is broken: {victim / METRICS_FILE}" in text  # the report says so too


def test_baseline_writes_nothing_and_check_names_the_broken_run(cli: Cli, root: Path, tmp_path: Path) -> None:
    good = tmp_path / "baseline.json"
    assert cli("baseline", root, "-o", good).exit_code == 0
    _negative(root / "synthetic" / "tde_smc")
    out = tmp_path / "b.json"
    result = cli("baseline", root, "-o", out)
    assert result.exit_code == 2 and not out.exists()
    (line,) = stderr_lines(result)
    assert line.startswith(f"error: {root / 'synthetic' / 'tde_smc' / METRICS_FILE}: rms_error.arm1_j1")
    skipped = cli("baseline", root, "-o", out, "--skip-broken")
    assert skipped.exit_code == 0 and [row[0] for row in json.loads(out.read_text())["runs"]] == [  # format 2
        "synthetic/ctc",
        "synthetic/ctc_smc",
    ]
    check = cli("check", root, "--baseline", good, "--format", "json")
    assert check.exit_code == 2 and stderr_lines(check) == [line]
    verdict = strict_json(check.stdout)
    assert [r["run"] for r in verdict["runs"] if not r["passed"]] == ["synthetic/tde_smc"]  # type: ignore[index]
    assert cli("check", root, "--baseline", good, "--skip-broken").exit_code == 1  # a skipped run is missing


# -- sweep stores ---------------------------------------------------------------------------------------


def _sweep_store(root: Path) -> Path:
    """A sweep store of two samples as spacectl sweep writes one: a manifest that holds together, and runs
    whose provenance names it."""
    samples = [{"id": "s0", "values": {"plant.mass": 1.0}}, {"id": "s1", "values": {"plant.mass": 2.0}}]
    hashes = {"sweep_sha256": "0" * 64, "scenario_sha256": "1" * 64, "robot_sha256": None}
    fingerprint = sweep_fingerprint(*hashes.values(), ["ctl"], samples)
    manifest = {
        "format": 1,
        "name": "tiny",
        "description": "two samples",
        "fingerprint": fingerprint,
        "sweep_file": "tiny.yaml",
        "scenario": "base.yaml",
        **hashes,
        "controllers": ["ctl"],
        "store": "metrics",
        "timeseries_every": None,
        "grid": {"plant.mass": [1.0, 2.0]},
        "draws": {},
        "seed": 0,
        "samples_per_point": None,
        "samples": samples,
        "created_at": "2026-01-01T00:00:00.000000Z",
        "spacectl_version": "0",
    }
    root.mkdir(parents=True)
    (root / "sweep.json").write_text(json.dumps(manifest))
    for sample in samples:
        record = {"name": "tiny", "sample": sample["id"], "values": sample["values"], "fingerprint": fingerprint}
        write_run(root, sample["id"], "ctl", fake_run(), DOC, {**prov(), "sweep": record}, timeseries_every=None)
    return root


@pytest.mark.slow
def test_sweep_report_names_a_corrupt_run(cli: Cli, tmp_path: Path) -> None:
    sweep = _sweep_store(tmp_path / "sweeps" / "tiny")
    _nan(sweep / "s1" / "ctl")
    out = tmp_path / "sweep.md"
    result = cli("report", sweep, "-o", out)
    assert result.exit_code == 2 and not out.exists()
    (line,) = stderr_lines(result)
    assert line.startswith(f"error: {sweep / 's1' / 'ctl' / METRICS_FILE}:") and "NaN is not a JSON number" in line
    skipped = cli("report", sweep, "-o", out, "--skip-broken")
    assert skipped.exit_code == 0, skipped.output
    assert stderr_lines(skipped) == [line.replace("error: ", "skipped: ", 1)]
    text = out.read_text()
    assert "| s1 | ctl | corrupt |" in text and "NaN is not a JSON number" in text


# -- leftovers --------------------------------------------------------------------------------------------


def test_dead_writers_leftovers_are_removed_at_the_next_write(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    write_run(out, "synthetic", "ctc", fake_run(), DOC, prov())
    folder = out / "synthetic"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        host = store.tmp_prefix().split("-")[1]
        old = store.PROCESS_START - 3600
        leftovers = {
            f".tmp-{host}-{dead_pid()}-a1b2": True,  # a writer of this host that died: removed
            f".tmp-{host}-{sleeper.pid}-c3d4": False,  # a live writer of this host: never touched, even old
            ".tmp-otherhost-123-e5f6": True,  # another host's, last touched before this process started
            ".tmp-otherhost-456-a7b8": False,  # another host's, touched since: perhaps writing now
            ".tmp-ctc-0123456789ab": True,  # the older unnamed form, from before this process
        }
        for name in leftovers:
            (folder / name).mkdir()
            (folder / name / METRICS_FILE).write_text("{}")
            if name.endswith(("c3d4", "e5f6", "0123456789ab")):
                os.utime(folder / name, (old, old))
        assert store.remove_stale_tmp(out) == []  # this process already wrote to the store once
        store._CLEANED.discard(Path(os.path.abspath(out)))  # as a new process would be
        write_run(out, "synthetic", "ctc_smc", fake_run(), DOC, prov())
        left = sorted(p.name for p in folder.iterdir() if p.name.startswith(".tmp-"))
        assert left == sorted(name for name, stale in leftovers.items() if not stale)
    finally:
        sleeper.kill()
        sleeper.wait()


@pytest.mark.slow
def test_report_skips_a_damaged_or_misnamed_time_series_when_asked(cli: Cli, root: Path, tmp_path: Path) -> None:
    damaged = root / "synthetic" / "ctc" / TIMESERIES_FILE
    damaged.write_bytes(b"not parquet")
    moved = (root / "synthetic" / "tde_smc").rename(root / "synthetic" / "tde_smc_copy")
    edit_metrics(moved, controller="tde_smc_copy")  # metrics.json agrees with the new place, the series not
    out = tmp_path / "r.md"
    result = cli("report", root, "-o", out)
    assert result.exit_code == 2 and not out.exists()
    first, second = stderr_lines(result)
    assert first.startswith(f"error: {damaged}: not a readable time series (")
    assert second == (
        f"error: {moved / TIMESERIES_FILE}: its metadata names synthetic/tde_smc, not its place in the store "
        "(synthetic/tde_smc_copy)"
    )
    skipped = cli("report", root, "-o", out, "--skip-broken")
    assert skipped.exit_code == 0 and len(stderr_lines(skipped)) == 2 and out.is_file()


def test_an_oversized_metrics_file_is_broken_without_being_parsed(
    cli: Cli, root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(store, "MAX_JSON_BYTES", 1 << 20)
    victim = root / "synthetic" / "ctc"
    (victim / METRICS_FILE).write_text("[" * (2 << 20))  # would also nest beyond any recursion limit
    result = cli("compare", root)
    assert result.exit_code == 2
    assert stderr_lines(result) == [
        f"error: {victim / METRICS_FILE}: {2 << 20} bytes, more than the 1 MiB a run's JSON file may have"
    ]


def test_deeply_nested_json_is_broken_not_a_crash(cli: Cli, root: Path) -> None:
    victim = root / "synthetic" / "ctc"
    (victim / METRICS_FILE).write_text("[" * 100_000 + "]" * 100_000)
    result = cli("compare", root)
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert stderr_lines(result) == [f"error: {victim / METRICS_FILE}: invalid JSON: nested too deeply"]


def test_report_names_a_time_series_whose_length_disagrees_with_the_samples(
    cli: Cli, root: Path, tmp_path: Path
) -> None:
    victim = root / "synthetic" / "ctc"
    edit_metrics(victim, samples=41)
    result = cli("report", root, "-o", tmp_path / "r.md")
    assert result.exit_code == 2
    assert stderr_lines(result) == [f"error: {victim / TIMESERIES_FILE}: 40 rows, but metrics.json has 41 samples"]


@pytest.mark.slow
def test_report_names_an_unreadable_stored_scenario(cli: Cli, root: Path, tmp_path: Path) -> None:
    victim = root / "synthetic" / "ctc" / "scenario.yaml"
    victim.write_text("name: [unclosed\n")
    result = cli("report", root, "-o", tmp_path / "r.md")
    assert result.exit_code == 2 and not (tmp_path / "r.md").exists()
    (line,) = stderr_lines(result)
    assert line.startswith(f"error: {victim}:2:1: <root>: invalid YAML: "), line
    assert cli("report", root, "-o", tmp_path / "r.md", "--skip-broken").exit_code == 0
