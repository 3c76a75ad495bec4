"""``spacectl examples``: the shipped files (:mod:`spacectl.files.shipped`), listed with their names or copied out
to be edited; importing this module registers the command on :data:`spacectl.cli.app.app`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..files.errors import SpacectlFileError
from ..files.shipped import copy_shipped, shipped_files
from .app import app, guarded, usage_error

__all__ = ["examples"]


def _description(path: Path) -> str:
    """The ``description:`` of a shipped file, on one line ('' when it has none or does not load)."""
    from ..files.yamlio import load_yaml

    try:
        data = load_yaml(path).data
    except SpacectlFileError:
        return ""
    return " ".join(str(data.get("description") or "").split()) if isinstance(data, dict) else ""


_EXAMPLES_HELP = "\n\n".join(
    [
        "List the files spacectl ships: the paper's cases and their robot, the reference-latency diagnostics, "
        "the other scenarios, robots and sweeps, each with its description.",
        "The commands that read a scenario, robot or sweep file (run, validate, show, sweep, urdf, mjcf) take "
        "one of them by name instead of a path: FOLDER:NAME is the package's scenarios/FOLDER/NAME.yaml (the "
        "repository's scenarios/ folder), so spacectl run paper:case_c runs Case C with no checkout at hand. A "
        "file whose path looks like a name is read as a path when written ./FOLDER:NAME.",
        "With --out DIR, copy them all into DIR (a new or empty folder, written whole or not at all) to edit "
        "them: their folders are kept, so extends, robot and sweep paths resolve among the copies.",
        "Example:  spacectl examples -o my_scenarios && spacectl run my_scenarios/paper/case_a.yaml",
    ]
)


@app.command(help=_EXAMPLES_HELP)
@guarded
def examples(
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="DIR", help="Copy the shipped files into DIR.", show_default=False),
    ] = None,
) -> None:
    """`spacectl examples` (help text: _EXAMPLES_HELP)."""
    if out is None:
        shipped = shipped_files()
        width = max(map(len, shipped), default=0)
        for name, path in shipped.items():
            typer.echo(f"{name:<{width}}  {_description(path)}".rstrip())
        return
    try:
        copies = copy_shipped(out)
    except FileExistsError as exc:
        raise usage_error(f"--out {exc}") from None
    typer.echo(f"copied {len(copies)} files into {out}")
