"""``spacectl baseline`` (stored runs -> a baseline file) and ``spacectl check`` (stored runs against it).

Importing this module registers both commands on :data:`spacectl.cli.app.app`. The library is
:mod:`spacectl.views.check`; a bad baseline or tolerances file is an input error (``file:line:column: field:
message``, exit 2), like every other input file.
"""

from __future__ import annotations

import math
import os
import shutil
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..files.errors import SpacectlFileError, located_where, problem_at, validate_model
from ..files.yamlio import Located, load_yaml
from ..run.exits import Exit
from .app import app, guarded, usage_error
from .stored import BROKEN_HELP, RunPaths, SkipBroken, collect_runs

if TYPE_CHECKING:  # spacectl.views.check is imported by these commands only, not by every spacectl command
    from ..views.check import Tolerances

__all__ = ["baseline", "check_runs"]


class CheckFormat(str, Enum):
    """Output formats of check."""

    table = "table"
    markdown = "markdown"
    junit = "junit"
    json = "json"


def _tolerances(path: Path | None, rtol: float | None, atol: float | None) -> tuple[Tolerances, str, Located | None]:
    """The tolerances and their why: from ``path`` (a tolerances file, returned loaded), else the defaults;
    rtol/atol over them."""
    from ..views.check import DEFAULT_WHY, Tolerances, TolerancesFile

    located = None
    if path is None:
        tolerances, why = Tolerances(), DEFAULT_WHY
    else:
        located = load_yaml(path)
        spec = validate_model(TolerancesFile, located, path)
        tolerances, why = Tolerances.model_validate(spec.model_dump(exclude={"why"})), spec.why
    given = [f"{name} {value:g}" for name, value in (("rtol", rtol), ("atol", atol)) if value is not None]
    if given:
        why += f" Default {' and '.join(given)} given on the command line of spacectl baseline."
    return tolerances.with_defaults(rtol, atol), why, located


def _tolerance_options(rtol: float | None, atol: float | None) -> None:
    """--rtol and --atol: finite and at least 0, else one line and exit 2."""
    for name, value in (("--rtol", rtol), ("--atol", atol)):
        if value is not None and not (math.isfinite(value) and value >= 0.0):
            raise usage_error(f"{name} must be a finite number at least 0 (got {value:g})")


_TOLERANCE_METAVAR = "X"


_BASELINE_HELP = "\n\n".join(
    [
        "Write the metrics of stored runs (every indicator per DOF, each run's status, divergence time and "
        "samples), their provenance (version, commit, scenario hashes) and each distinct resolved scenario once "
        "(as the fields where it differs from the first), as a baseline file for spacectl check. RUN is a run "
        "directory or a run store (a sweep's: DIR/NAME). A row per run: 100,000 runs are about 70 MB.",
        "Tolerances: --tolerances FILE (YAML or JSON: why, rtol, atol, time_atol, and metrics / dofs / runs "
        "overrides, as in baselines/paper.tolerances.yaml), else spacectl's measured defaults; --rtol and --atol "
        "replace the defaults (finite, at least 0). A tolerance for a run or a DOF the runs do not have is an "
        "error, located in the file. Written deliberately, never by CI. OUT is replaced atomically.",
        "A broken run (its files missing, not strict JSON, or disagreeing with its place in the store or with "
        "each other) is named on stderr and nothing is written, exit 2, unless --skip-broken.",
        "Example:  spacectl baseline runs/paper --tolerances baselines/paper.tolerances.yaml -o baselines/paper.json",
    ]
)


@app.command(help=_BASELINE_HELP)
@guarded
def baseline(
    runs: RunPaths,
    output: Annotated[
        Path, typer.Option("--out", "-o", metavar="FILE", help="Baseline file to write.", show_default=False)
    ],
    tolerances: Annotated[
        Path | None,
        typer.Option("--tolerances", metavar="FILE", help="Tolerances and their why.", show_default=False),
    ] = None,
    rtol: Annotated[
        float | None, typer.Option("--rtol", metavar=_TOLERANCE_METAVAR, help="Default relative tolerance (>= 0).")
    ] = None,
    atol: Annotated[
        float | None, typer.Option("--atol", metavar=_TOLERANCE_METAVAR, help="Default absolute tolerance (>= 0).")
    ] = None,
    skip_broken: SkipBroken = False,
) -> None:
    """`spacectl baseline`: stored runs -> a baseline file (help text: _BASELINE_HELP)."""
    from ..views.baseline import make_baseline, run_keys, tolerance_problems, write_baseline

    _tolerance_options(rtol, atol)
    chosen, why, located = _tolerances(tolerances, rtol, atol)
    stored, failed = collect_runs(runs, skip_broken)
    if failed:  # a baseline without some runs is written only when asked for
        raise typer.Exit(Exit.BROKEN)
    if located is not None and tolerances is not None:  # runs and DOFs the file names must be among these
        where = located_where(located, tolerances)
        problems = tolerance_problems(chosen, run_keys(stored))
        if problems:
            raise SpacectlFileError([problem_at(where, loc, message, key=True) for loc, message in problems])
    try:
        document = make_baseline(stored, chosen, why)
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    write_baseline(output, document)
    size = document["size"]
    typer.echo(f"wrote {output} ({size['runs']} runs, {size['scenarios']} scenarios)")


_CHECK_HELP = "\n\n".join(
    [
        "Check stored runs against a baseline file: every indicator per DOF within |now - baseline| <= atol + "
        "rtol |baseline|, the same status (ok / diverged, the divergence time within time_atol) and samples, no "
        "missing and no extra run. RUN is a run directory or a run store.",
        "Exits 0 with a one-line summary when everything is within tolerance. Exits 1 with, first, one line per "
        "failing run saying why: the fields of its scenario that changed since the baseline (controllers.tde_smc."
        "gain.0 0.5 -> 0.6; runs with the same cause share a line), or that its scenario is the same (the code "
        "or the environment moved it); then the worst values that moved (metric, DOF, baseline, now, relative "
        "change, times the tolerance; 5 per run, 10 runs, in 100 columns); then the summary. 2 for a bad or "
        "unreadable baseline. --rtol/--atol replace the baseline's defaults (finite, at least 0; its per-metric, "
        "per-DOF and per-run tolerances still apply). --format junit gives JUnit XML (one test case per run; "
        "characters XML cannot hold written as \\x1b), markdown a summary for a CI job to post, json every value.",
        BROKEN_HELP + " A skipped run is missing from the check (exit 1).",
        "Example:  spacectl check runs/paper --baseline baselines/paper.json --format junit > check.xml",
    ]
)


@app.command(name="check", help=_CHECK_HELP)
@guarded
def check_runs(
    runs: RunPaths,
    baseline_file: Annotated[
        Path, typer.Option("--baseline", metavar="FILE", help="Baseline file (spacectl baseline).", show_default=False)
    ],
    rtol: Annotated[
        float | None, typer.Option("--rtol", metavar=_TOLERANCE_METAVAR, help="Replace the default rtol (>= 0).")
    ] = None,
    atol: Annotated[
        float | None, typer.Option("--atol", metavar=_TOLERANCE_METAVAR, help="Replace the default atol (>= 0).")
    ] = None,
    output: Annotated[CheckFormat, typer.Option("--format", help="Output format.")] = CheckFormat.table,
    skip_broken: SkipBroken = False,
) -> None:
    """`spacectl check`: stored runs against a baseline (help text: _CHECK_HELP)."""
    from ..views.check import check, read_baseline, render_json, render_junit, render_markdown, render_text

    _tolerance_options(rtol, atol)
    spec = read_baseline(baseline_file)
    stored, failed = collect_runs(runs, skip_broken)
    try:
        result = check(spec, stored, name=os.fspath(baseline_file), rtol=rtol, atol=atol)
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    if output is CheckFormat.markdown:
        typer.echo(render_markdown(result), nl=False)
    elif output is CheckFormat.junit:
        typer.echo(render_junit(result), nl=False)
    elif output is CheckFormat.json:
        typer.echo(render_json(result), nl=False)
    else:
        typer.echo(render_text(result, _width()), nl=False)
    if failed:
        raise typer.Exit(Exit.BROKEN)
    if not result.passed:
        raise typer.Exit(Exit.FAILED)


def _width() -> int:
    """The text table's width: the terminal's (COLUMNS, else the tty), at most 100 and at least 60."""
    columns = os.environ.get("COLUMNS", "")
    width = int(columns) if columns.isdigit() else shutil.get_terminal_size((100, 24)).columns
    return max(60, min(100, width))
