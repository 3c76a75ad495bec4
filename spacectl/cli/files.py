"""``spacectl validate``, ``show``, ``list``, ``schema``, ``urdf``, ``mjcf`` and ``import``: the commands over
input files (scenario, robot and sweep files; URDF and MJCF robot files), registered on
:data:`spacectl.cli.app.app` when this module is imported."""

from __future__ import annotations

import json
from collections.abc import Callable
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer
from pydantic import BaseModel

from ..files.errors import FILE_MARKERS, Problem, SpacectlFileError, one_line
from ..files.fileio import write_text_atomic
from ..files.yamlio import Located, dump_yaml, load_yaml
from ..formats.robots import load_robot_file
from ..run.exits import Exit
from ..schema.robot import RobotFile, RobotFileOnDisk
from ..schema.scenario import ScenarioFile
from ..schema.sweep import SweepFile
from .app import app, guarded, print_problems
from .shipped import FILE_HELP, shipped_path, shipped_paths

__all__ = ["import_", "list_", "mjcf", "schema", "show", "urdf", "validate"]


# -- validate -----------------------------------------------------------------------------------------

# File kinds `validate` knows, in detection order: (name, top-level keys that identify it, checker).


def _check_scenario(path: Path, located: Located) -> object:
    from ..scenario.load import ScenarioSource

    return ScenarioSource(path, located).load()  # the file is parsed once


def _check_robot(path: Path, located: Located) -> object:
    from ..formats.robots import robot_from_located

    return robot_from_located(located, path)  # arms read from URDF or MJCF files expanded


def _check_sweep(path: Path, located: Located) -> object:
    from ..run.expand import load_sweep

    return load_sweep(path)


_FILE_KINDS: list[tuple[str, frozenset[str], Callable[[Path, Located], object]]] = [
    ("sweep", FILE_MARKERS["sweep"], _check_sweep),
    ("scenario", FILE_MARKERS["scenario"], _check_scenario),
    ("robot", FILE_MARKERS["robot"], _check_robot),
]


def _detect_kind(located: Located, path: Path) -> Callable[[Path, Located], object]:
    """The checker for a loaded file, chosen by its top-level keys (any identifying key is enough)."""
    keys = set(located.data)
    for _name, markers, check in _FILE_KINDS:
        if keys & markers:
            return check
    known = "; ".join(f"a {name} file has {', '.join(sorted(m))}" for name, m, _ in _FILE_KINDS)
    line, column = located.position(())
    raise SpacectlFileError([Problem(str(path), line, column, "<root>", f"unrecognised file ({known})")])


def _sweep_size(checked: object) -> str:
    """For a sweep: the runs it makes and about how much its store holds, from its first sample."""
    from ..run.expand import Sweep

    if not (isinstance(checked, tuple) and isinstance(checked[0], Sweep)):
        return ""
    sweep, source = checked
    size = sweep.store_bytes(source.load(sweep.overrides(sweep.samples[0])))
    samples, controllers = len(sweep.samples), len(sweep.controllers)
    return (
        f": {samples} sample{'s' * (samples != 1)} x {controllers} controller{'s' * (controllers != 1)} ="
        f" {sweep.runs} run{'s' * (sweep.runs != 1)}, about {_bytes(size)} in the store (store: {sweep.spec.store})"
    )


def _robot_summary(checked: object) -> str:
    """For a URDF or MJCF file: what it converts to (base, arms, DOFs, tips)."""
    from ..formats.robot_import import ImportedRobot

    if not isinstance(checked, ImportedRobot):
        return ""
    robot = checked.description
    arms = ", ".join(f"{arm.name} ({len(arm.links)})" for arm in robot.arms)
    dofs = (3 if robot.kind == "planar" else 6) + len(robot.joint_names)
    return (
        f": {robot.kind} base of {robot.base.mass:.6g} kg, {len(robot.arms)} arm{'s' * (len(robot.arms) != 1)}"
        f" [{arms}], {len(robot.joint_names)} joints ({dofs} DOFs with the base), tips {', '.join(robot.tip_names)}"
    )


def _bytes(n: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB"):
        if n < 1000:
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} TB"


def _validate_file(path: Path) -> object:
    """Load ``path``, recognise what kind of file it is and validate it (a scenario: with its robot; a URDF
    or MJCF file: as the robot file it converts to)."""
    from ..formats.robot_import import import_robot, is_tree_file

    if is_tree_file(path):
        return import_robot(path)
    located = load_yaml(path)
    return _detect_kind(located, path)(path, located)


@app.command()
@guarded
def validate(
    files: Annotated[
        list[Path],
        typer.Argument(
            metavar="FILE",
            help=f"Scenario, robot or sweep files to check: {FILE_HELP}.",
            callback=shipped_paths,
            show_default=False,
        ),
    ],
) -> None:
    """Check scenario and robot files, reporting every problem as FILE:LINE:COLUMN: FIELD: MESSAGE.

    A scenario is checked with everything it extends and its robot, down to the controller settings and
    the reachability of its grasp targets; a sweep with every sample's scenario. Prints "FILE: ok" for each
    valid file (a sweep: with the runs it makes and about how much its store holds); exits 2 if any file
    has problems.

    Example:  spacectl validate scenarios/paper/*.yaml scenarios/robots/*.yaml
    """
    failed = False
    for path in files:
        try:
            checked = _validate_file(path)
        except SpacectlFileError as exc:
            print_problems(exc.problems)
            failed = True
        else:
            typer.echo(one_line(f"{path}: ok{_sweep_size(checked)}{_robot_summary(checked)}"))
    if failed:
        raise typer.Exit(Exit.INVALID)


# -- show ---------------------------------------------------------------------------------------------


@app.command()
@guarded
def show(
    scenario: Annotated[
        Path,
        typer.Argument(
            metavar="SCENARIO", help=f"Scenario file: {FILE_HELP}.", callback=shipped_path, show_default=False
        ),
    ],
    output: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="FILE", help="Write to FILE instead of printing.", show_default=False),
    ] = None,
    assignments: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="PATH=VALUE", help="Override a field (repeatable).", show_default=False),
    ] = None,
    defaults: Annotated[
        bool, typer.Option("--defaults", help="Write out every field, the defaults too (controllers' included).")
    ] = False,
) -> None:
    """Print a scenario with every extends applied: one self-contained document that validates on its own.

    Its robot is inline, so the document runs wherever it is put (FILE is written atomically). A gain given
    {per_inertia: k} is written as its numbers, k H_ii(q0), with a comment line naming k. With --defaults,
    every field the document leaves to its default is written out with that default.

    Example:  spacectl show scenarios/paper/case_d.yaml -o case_d_resolved.yaml
    """
    from ..scenario.load import load_scenario
    from ..scenario.overrides import parse_assignments

    overrides = parse_assignments(assignments or [])
    loaded = load_scenario(scenario, overrides)  # every check of validate, so that what is shown runs
    document = loaded.document or {}
    if defaults:
        document = _with_defaults(document)
    body = _with_gain_notes(dump_yaml(document), loaded.controllers)
    text = f"# {scenario} with every extends applied (spacectl show)\n" + body
    if output is None:
        typer.echo(text, nl=False)
    else:
        write_text_atomic(output, text)
        typer.echo(f"wrote {output}")


def _with_gain_notes(text: str, controllers: dict) -> str:
    """``text`` (a dumped resolved document) with a comment line above each gain that was given
    ``{per_inertia: k}``, naming k and its unit: the numbers below it are k H_ii(q0)."""
    from ..control import controller_types
    from ..files.yamlio import parse_yaml
    from ..schema.units import factor_unit

    notes: dict[int, str] = {}
    located = parse_yaml(text)
    for name, controller in controllers.items():
        fields = {info.alias or n: info for n, info in controller_types()[controller.type].config.model_fields.items()}
        for key, k in controller.per_inertia.items():
            line, column = located.position(("controllers", name, key), key=True)
            unit = factor_unit(fields[key])
            in_unit = "" if unit is None else " dimensionless" if unit == "1" else f" in {unit}"
            factor = json.dumps(k)
            notes[line] = (
                f"{' ' * (column - 1)}# {key} = {{per_inertia: {factor}}}: k x H_ii(q0), k{in_unit}, H the"
                " controllers' model at the initial state"
            )
    lines = text.splitlines(keepends=True)
    for line in sorted(notes, reverse=True):
        lines.insert(line - 1, notes[line] + "\n")
    return "".join(lines)


def _with_defaults(document: dict) -> dict:
    """A resolved document with every default written out: the scenario's sections, its inline robot and
    each controller's settings (by its type's config)."""
    from ..control import controller_types

    spec = ScenarioFile.model_validate(document)
    full = spec.model_dump(mode="json", by_alias=True, exclude={"extends"})
    full["controllers"] = {
        name: controller_types()[raw["type"]].config.model_validate(raw).model_dump(mode="json", by_alias=True)
        for name, raw in spec.controllers.items()
    }
    return full


# -- list ---------------------------------------------------------------------------------------------


@app.command(name="list")
@guarded
def list_() -> None:
    """List every section of a scenario file with its fields, down to the inline robot and the disturbance
    terms, then the controller types it can use with theirs.

    Each field: name, type (with its bounds), default (or "required"), unit and description; "N | N m" is
    N on a DOF that is a length, N m on a rotation. Controller types come from the registry: the built-ins
    and any installed through the "spacectl.controllers" entry points.

    Example:  spacectl list
    """
    from .catalog import catalog_lines  # the controller types, with their kernels

    typer.echo("\n".join(catalog_lines()))


# -- schema -------------------------------------------------------------------------------------------


class SchemaKind(str, Enum):
    """Files whose JSON Schema `spacectl schema` can print."""

    robot = "robot"
    scenario = "scenario"
    sweep = "sweep"


_KINDS = ", ".join(kind.value for kind in SchemaKind)
_SCHEMA_MODELS: dict[SchemaKind, type[BaseModel]] = {SchemaKind.robot: RobotFileOnDisk, SchemaKind.sweep: SweepFile}


@app.command()
@guarded
def schema(
    kind: Annotated[
        SchemaKind, typer.Argument(metavar="KIND", help=f"Which file's schema: {_KINDS}.")
    ] = SchemaKind.robot,
) -> None:
    """Print the JSON Schema of a file of kind KIND (for editors and other tools).

    A scenario's schema is that of the document after every extends is applied (spacectl show). Fields
    with a unit carry it as "unit": a symbol, or {"linear": ..., "rotational": ...} for a value on DOFs.

    Example:  spacectl schema scenario > scenario.schema.json
    """
    if kind is SchemaKind.scenario:
        from ..scenario.resolve import scenario_json_schema

        document = scenario_json_schema()
    else:
        document = _SCHEMA_MODELS[kind].model_json_schema()
    typer.echo(json.dumps(document, indent=2))


# -- urdf, mjcf ---------------------------------------------------------------------------------------
# The exporters (spacectl/formats/urdf.py, spacectl/formats/mjcf.py) are imported lazily: only these commands need them.

_RobotArg = Annotated[
    Path,
    typer.Argument(metavar="ROBOT.yaml", help=f"Robot file: {FILE_HELP}.", callback=shipped_path, show_default=False),
]
_ExportOut = Annotated[Path, typer.Option("--out", "-o", metavar="FILE", help="File to write.", show_default=False)]


@app.command()
@guarded
def urdf(robot: _RobotArg, output: _ExportOut) -> None:
    """Export a robot file as URDF; OUT is replaced atomically, never left half-written.

    Example:  spacectl urdf scenarios/robots/paper_dual_arm.yaml -o paper_dual_arm.urdf
    """
    from ..formats.urdf import robot_to_urdf

    _export(robot, output, robot_to_urdf)


@app.command()
@guarded
def mjcf(
    robot: _RobotArg,
    output: _ExportOut,
    timestep: Annotated[float, typer.Option(min=1e-9, help="MuJoCo's RK4 step (s).")] = 0.001,
) -> None:
    """Export a robot file as MJCF for MuJoCo: zero gravity, no contacts, RK4, the dynamics spacectl computes.

    OUT is replaced atomically. A planar base moves on slide x, slide y and hinge z joints of its one body, a
    spatial base on a free joint; each slide and hinge joint has a motor. A body MuJoCo would refuse (a mass
    or a principal moment of inertia below its mjMINVAL, 1e-15) is a problem of the robot file: exit 2,
    nothing written.

    Example:  spacectl mjcf scenarios/robots/paper_dual_arm.yaml -o paper_dual_arm.xml
    """
    from ..files.errors import located_where, problem_at
    from ..formats.mjcf import mujoco_problems, robot_to_mjcf
    from ..formats.robot_import import import_robot, is_tree_file
    from ..formats.robots import robot_from_located

    located = import_robot(robot) if is_tree_file(robot) else load_yaml(robot)
    spec = located.spec if is_tree_file(robot) else robot_from_located(located, robot)  # type: ignore[union-attr]
    if problems := mujoco_problems(spec):  # said where the robot file has them, nothing written
        where = located_where(located, robot)
        raise SpacectlFileError([problem_at(where, loc, message) for loc, message in problems])
    write_text_atomic(output, robot_to_mjcf(spec, timestep=timestep))
    typer.echo(f"wrote {output}")


def _export(robot: Path, output: Path, render: Callable[[RobotFile], str]) -> None:
    """Validate a robot file, render it and write OUT atomically."""
    write_text_atomic(output, render(load_robot_file(robot)))
    typer.echo(f"wrote {output}")


# -- import -------------------------------------------------------------------------------------------


@app.command(name="import")
@guarded
def import_(
    source: Annotated[
        Path,
        typer.Argument(metavar="FILE", help="URDF (.urdf) or MJCF (.xml) file.", show_default=False),
    ],
    output: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="FILE", help="Write to FILE instead of printing.", show_default=False),
    ] = None,
    lock: Annotated[
        list[str] | None,
        typer.Option("--lock", metavar="JOINT", help="Hold a joint at zero, fixed (repeatable).", show_default=False),
    ] = None,
) -> None:
    """Convert a URDF or MJCF file into the equivalent robot file (YAML), so that a study can pin it.

    The file's root link is the base (or the child of a floating joint; a planar joint about z makes a planar
    base), every chain leaving it an arm named after its first joint, fixed joints (and --lock'ed ones) are
    merged exactly, DOF names are the file's joint names. The output starts with a comment naming FILE and
    its sha256; it is written atomically, and nothing at all on a problem (exit 2, each problem at its line
    of FILE). docs/robots-urdf.md has the mapping.

    Example:  spacectl import ur5_robot.urdf -o ur5.yaml
    """
    from ..formats.robot_import import import_robot

    locked = tuple(lock or ())
    imported = import_robot(source, lock=locked)
    header = f"# spacectl import of {source} (sha256 {imported.sha256})"
    if locked:
        header += f", locked at zero: {', '.join(locked)}"
    text = one_line(header) + "\n" + dump_yaml(imported.data)
    if output is None:
        typer.echo(text, nl=False)
    else:
        write_text_atomic(output, text)
        typer.echo(one_line(f"wrote {output}{_robot_summary(imported)}"))
