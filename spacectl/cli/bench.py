"""``spacectl bench-law``: the cost of each control law of a scenario (ns per call in compiled code), beside the
plant's, the loop's and, from a run store, the accuracy: the command-line surface of
:mod:`spacectl.run.lawcost`."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from ..files.fileio import folder_problem, write_text_atomic
from .app import app, console, guarded, usage_error
from .progress import CompileNotice
from .shipped import FILE_HELP, shipped_path

__all__ = ["bench_law"]


class CostFormat(str, Enum):
    """Output formats of bench-law."""

    text = "text"
    json = "json"
    markdown = "markdown"


_BENCH_LAW_HELP = "\n\n".join(
    [
        "Measure what each control law of the scenario costs: its evaluation time per call (ns) in compiled code, "
        "with no plant, over the states it received in its own closed-loop run of the scenario (run first, not "
        "stored), the empty loop's cost taken off; the median and spread (least-greatest) over --repeats; calls "
        "per second; the plant's time per sample (its RK4 substeps) and the whole loop's step, and the law's share "
        "of it. With --runs, the largest RMS error (Eq. 43) of each controller's stored run of the scenario "
        "beside it (* when the stored run was made from another version of the scenario).",
        "A measurement, not a result: the figures depend on the machine and its load (the JSON records both). "
        "--format json (or -o FILE, written atomically) gives the document spacectl report --law-cost reads.",
        "Example:  spacectl bench-law paper:case_c --runs runs/paper --format markdown",
    ]
)


@app.command("bench-law", help=_BENCH_LAW_HELP)
@guarded
def bench_law(
    scenario: Annotated[
        Path,
        typer.Argument(metavar="SCENARIO", help=f"Scenario file: {FILE_HELP}.", callback=shipped_path),
    ],
    controller: Annotated[
        list[str] | None,
        typer.Option(
            "--controller", "-c", metavar="NAME", help="Only this controller (repeatable).", show_default=False
        ),
    ] = None,
    calls: Annotated[int, typer.Option("--calls", min=1, metavar="N", help="Law calls per timed repeat.")] = 20_000,
    repeats: Annotated[int, typer.Option("--repeats", min=1, metavar="R", help="Timed repeats (median, spread).")] = 7,
    runs: Annotated[
        Path | None,
        typer.Option(
            "--runs", metavar="DIR", help="Run store with the scenario's runs (their RMS error).", show_default=False
        ),
    ] = None,
    assignments: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            metavar="PATH=VALUE",
            help="Override a field of the scenario (repeatable), e.g. --set simulation.duration=2; VALUE is YAML.",
            show_default=False,
        ),
    ] = None,
    output: Annotated[CostFormat, typer.Option("--format", help="Output format.")] = CostFormat.text,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="FILE", help="Write the JSON document to FILE too.", show_default=False),
    ] = None,
) -> None:
    """`spacectl bench-law` (help text: _BENCH_LAW_HELP)."""
    from ..run.lawcost import bench_law as measure
    from ..run.lawcost import cost_document, cost_markdown, cost_note, cost_rows, stored_accuracy
    from ..scenario.load import load_scenario
    from ..scenario.overrides import parse_assignments

    if runs is not None and not runs.is_dir():
        raise usage_error(f"--runs {runs}: no such run store (a directory)")
    if out is not None and (problem := folder_problem(out.parent)) is not None:
        raise usage_error(f"--out {out}: {problem}")
    loaded = load_scenario(scenario, parse_assignments(assignments or []))
    names = controller or []
    if unknown := [n for n in names if n not in loaded.controllers]:
        raise usage_error(
            f"--controller {unknown[0]}: scenario {loaded.name!r} has none (it has: {', '.join(loaded.controllers)})"
        )
    accuracy = stored_accuracy(runs, loaded) if runs is not None else None
    with CompileNotice(show=True):
        costs = measure(loaded, names, calls=calls, repeats=repeats)
    doc = cost_document(loaded, costs, accuracy)
    text = json.dumps(doc, indent=2) + "\n"
    if out is not None:
        write_text_atomic(out, text)
    if output is CostFormat.json:
        typer.echo(text, nl=False)
    elif output is CostFormat.markdown:
        typer.echo(cost_markdown(doc))
    else:
        from rich.table import Table

        from ..run.lawcost import COLUMNS

        table = Table()
        for i, header in enumerate(COLUMNS):
            table.add_column(header, justify="left" if i < 2 else "right")
        for row in cost_rows(doc):
            table.add_row(*row)
        shown = console()
        shown.print(table)
        shown.print(cost_note(doc))
