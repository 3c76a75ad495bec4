"""The ``spacectl`` command line: a thin layer over the library.

Exit codes: 0 success, 1 unexpected internal error, 2 invalid input (every problem is printed as
``file:line:column: field: message``). ``SPACECTL_DEBUG=1`` shows tracebacks of internal errors.
"""

from __future__ import annotations

import functools
import gc
import json
import logging
import os
import secrets
from collections.abc import Callable
from enum import Enum
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Literal, TypeVar, Union, get_args, get_origin

import typer
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from .controllers import controller_types
from .errors import FILE_MARKERS, Problem, SpacectlFileError, exception_line, load_robot_file, validate_model
from .robot_file import RobotFile
from .scenario_file import DisturbanceSpec, ScenarioFile
from .scenario_loader import dump_yaml, load_scenario, resolved_document
from .yamlio import Located, load_yaml

__all__ = ["app", "main"]

F = TypeVar("F", bound=Callable[..., Any])

app = typer.Typer(
    name="spacectl",
    help="Simulate and control multi-arm free-flying space robots.\n\n"
    "Exit status: 0 ok; 1 a run diverged or failed (or, for check, a value drifted); 2 invalid input; 3 a run "
    "already stored (run, without --force); 130 (143) interrupted by Ctrl-C (SIGTERM).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _flags_as_flags() -> None:
    """Show a boolean flag as a flag and an argument by its metavar, not as ``<bool>`` or ``<list[Path]>``
    (typer's rich help prints the Python type in its type column)."""
    from typer.core import TyperArgument, TyperOption

    option_type = TyperOption.display_type_rich
    TyperOption.display_type_rich = lambda self, ctx: None if self.is_flag else option_type(self, ctx)
    TyperArgument.display_type_rich = lambda self, ctx: None


_flags_as_flags()


def _version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"spacectl {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Simulate and control multi-arm free-flying space robots."""


def main() -> None:
    """Console-script entry point (``spacectl = "spacectl.cli:main"``). The library's log records (the
    compile notice) are the API's; the commands say the same on stderr in their own words."""
    logging.getLogger("spacectl").addHandler(logging.NullHandler())
    try:
        app(prog_name="spacectl")
    finally:
        # Leave every object to the end of the process: the interpreter's last collections would walk all
        # of numba's and pyarrow's objects on the way out (0.1-0.3 s). Files are closed by then.
        gc.freeze()


def _debug() -> bool:
    return os.environ.get("SPACECTL_DEBUG", "") not in {"", "0"}


def _print_problems(problems: list[Problem]) -> None:
    for problem in problems:
        typer.echo(str(problem), err=True)


def _guarded(func: F) -> F:
    """Turn input problems into exit 2, an interrupt outside the runs into exit 130 and unexpected errors into
    one ``error:`` line and exit 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except SpacectlFileError as exc:
            _print_problems(exc.problems)
            raise typer.Exit(2) from None
        except (typer.Exit, typer.Abort, typer.TyperException):
            raise
        except KeyboardInterrupt:  # before any run started (runs trap the signal: spacectl.interrupts)
            typer.echo("interrupted: nothing was written", err=True)
            raise typer.Exit(130) from None
        except Exception as exc:
            if _debug():
                raise
            typer.echo(f"error: {exception_line(exc)} (SPACECTL_DEBUG=1 shows a traceback)", err=True)
            raise typer.Exit(1) from None

    return wrapper  # type: ignore[return-value]


# -- validate -----------------------------------------------------------------------------------------

# File kinds `validate` knows, in detection order: (name, top-level keys that identify it, checker).


def _check_scenario(path: Path, located: Located) -> object:
    from .scenario_loader import ScenarioSource

    return ScenarioSource(path, located).load()  # the file is parsed once


def _check_robot(path: Path, located: Located) -> object:
    return validate_model(RobotFile, located, path)


def _check_sweep(path: Path, located: Located) -> object:
    from .sweep.expand import load_sweep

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


def _validate_file(path: Path) -> object:
    """Load ``path``, recognise what kind of file it is and validate it (a scenario: with its robot)."""
    located = load_yaml(path)
    return _detect_kind(located, path)(path, located)


@app.command()
@_guarded
def validate(
    files: Annotated[
        list[Path],
        typer.Argument(metavar="FILE", help="Scenario, robot or sweep files to check.", show_default=False),
    ],
) -> None:
    """Check scenario and robot files, reporting every problem as FILE:LINE:COLUMN: FIELD: MESSAGE.

    A scenario is checked with everything it extends and its robot, down to the controller settings and
    the reachability of its grasp targets. Prints "FILE: ok" for each valid file; exits 2 if any file has
    problems.

    Example:  spacectl validate scenarios/paper/*.yaml scenarios/robots/*.yaml
    """
    failed = False
    for path in files:
        try:
            _validate_file(path)
        except SpacectlFileError as exc:
            _print_problems(exc.problems)
            failed = True
        else:
            typer.echo(f"{path}: ok")
    if failed:
        raise typer.Exit(2)


# -- show ---------------------------------------------------------------------------------------------


@app.command()
@_guarded
def show(
    scenario: Annotated[Path, typer.Argument(metavar="SCENARIO", help="Scenario file.", show_default=False)],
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

    Its robot is inline, so the document runs wherever it is put (FILE is written atomically). With
    --defaults, every field the document leaves to its default is written out with that default.

    Example:  spacectl show scenarios/paper/case_d.yaml -o case_d_resolved.yaml
    """
    from .overrides import parse_assignments

    overrides = parse_assignments(assignments or [])
    load_scenario(scenario, overrides)  # every check of validate, so that what is shown runs
    document = resolved_document(scenario, overrides)
    if defaults:
        document = _with_defaults(document)
    text = f"# {scenario} with every extends applied (spacectl show)\n" + dump_yaml(document)
    if output is None:
        typer.echo(text, nl=False)
    else:
        _write_atomic(output, text)
        typer.echo(f"wrote {output}")


def _with_defaults(document: dict) -> dict:
    """A resolved document with every default written out: the scenario's sections, its inline robot and
    each controller's settings (by its type's config)."""
    spec = ScenarioFile.model_validate(document)
    full = spec.model_dump(mode="json", by_alias=True, exclude={"extends"})
    full["controllers"] = {
        name: controller_types()[raw["type"]].config.model_validate(raw).model_dump(mode="json", by_alias=True)
        for name, raw in spec.controllers.items()
    }
    return full


# -- list ---------------------------------------------------------------------------------------------


@app.command(name="list")
@_guarded
def list_() -> None:
    """List every section of a scenario file with its fields, then the controller types and disturbance
    kinds it can use with theirs.

    Each field: name, type (with its bounds), default (or "required") and description (units in
    parentheses). Controller types come from the registry: the built-ins and any installed through the
    "spacectl.controllers" entry points.

    Example:  spacectl list
    """
    typer.echo("\n".join(_catalog_lines()))


# The disturbance terms a `disturbances:` entry sums; its other fields (dofs, frame) are common to all.
_DISTURBANCE_KINDS = ("sines", "constant", "steps", "noise")


def _catalog_lines() -> list[str]:
    lines = ["Scenario file sections (spacectl schema scenario gives the same as JSON Schema):"]
    lines += _section_lines(ScenarioFile, "", skip=frozenset({"robot", "controllers", "disturbances"}))
    lines += ["", "Controller types (controllers.<name>.type):"]
    for name, ctype in controller_types().items():
        lines += ["", f"{name}: {ctype.summary}" if ctype.summary else name]
        lines += _table([_field_row(field, info) for field, info in ctype.config.model_fields.items()])
    lines += ["", "(float | list[float]: one value for every DOF, or one value per DOF of the robot)"]
    lines += ["", "Disturbances (each entry of disturbances: applies the sum of its terms to each of its DOFs):"]
    fields = DisturbanceSpec.model_fields
    common = [_field_row(f, info) for f, info in fields.items() if f not in _DISTURBANCE_KINDS]
    lines += _table(common)
    for kind in _DISTURBANCE_KINDS:
        info = fields[kind]
        lines += ["", f"{kind}: {_type_text(info.annotation)}, default {_default_text(info)}"]
        nested = _model_in(info.annotation)
        if nested is not None:
            lines += _table([_field_row(f, sub) for f, sub in nested.model_fields.items()])
    return lines


_KEY_NAMES = {"links": "<arm>.<link>", "payload": "<arm>", "goals": "<arm>"}  # what a mapping's keys are


def _section_lines(
    model: type[BaseModel], prefix: str, skip: frozenset[str] = frozenset(), seen: dict | None = None
) -> list[str]:
    """The fields of ``model`` as a table, then each nested section's (``initial.base``, ``payload.<arm>``);
    a section met before is named, not repeated."""
    seen = {} if seen is None else seen
    seen[model] = prefix
    fields = {name: info for name, info in model.model_fields.items() if name not in skip}
    rows = _table([_field_row(n, i) for n, i in fields.items()])
    lines = [f"  {prefix or '(top level)'}", *("  " + row for row in rows)]
    for name, info in fields.items():
        nested = _model_in(info.annotation)
        if nested is None or nested is model:
            continue
        key = _KEY_NAMES.get(name, "<name>") if get_origin(info.annotation) is dict else ""
        path = ".".join(p for p in (prefix, name, key) if p)
        if nested in seen:
            lines += ["", f"  {path}: the fields of {seen[nested]}"]
        else:
            lines += ["", *_section_lines(nested, path, seen=seen)]
    return lines


def _table(rows: list[list[str]]) -> list[str]:
    """Rows of (name, type, default, description) as aligned, indented columns."""
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    return ["  " + "  ".join(cell.ljust(w) for cell, w in zip(row, [*widths, 0], strict=True)).rstrip() for row in rows]


def _field_row(name: str, info: FieldInfo) -> list[str]:
    """(YAML name, type with bounds, default or "required", description) of one pydantic field."""
    bounds = [f"{_BOUNDS[type(m).__name__]} {_number_text(v)}" for m in info.metadata for v in _bound_values(m)]
    kind = _type_text(info.annotation) + (f" ({', '.join(bounds)})" if bounds else "")
    return [info.alias or name, kind, _default_text(info), info.description or ""]


_BOUNDS = {"Gt": ">", "Ge": ">=", "Lt": "<", "Le": "<=", "MinLen": "length >=", "MaxLen": "length <="}


def _bound_values(meta: object) -> list[object]:
    attr = {"Gt": "gt", "Ge": "ge", "Lt": "lt", "Le": "le", "MinLen": "min_length", "MaxLen": "max_length"}
    name = attr.get(type(meta).__name__)
    return [] if name is None else [getattr(meta, name)]


def _number_text(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _default_text(info: FieldInfo) -> str:
    if info.is_required():
        return "required"
    value = info.get_default(call_default_factory=True)
    if isinstance(value, BaseModel):
        value = value.model_dump(by_alias=True)
    return repr(value) if isinstance(value, str) else json.dumps(value, default=str)


def _type_text(annotation: Any) -> str:
    """A field's type as a user reads it: float | list[float], 'sat' | 'sgn', NoiseSpec | null."""
    origin, args = get_origin(annotation), get_args(annotation)
    if annotation is type(None):
        return "null"
    if origin is Literal:
        return " | ".join(repr(a) for a in args)
    if origin is Annotated:
        return _type_text(args[0])
    if origin in (Union, UnionType):
        return " | ".join(_type_text(a) for a in args)
    if origin is not None:
        return f"{getattr(origin, '__name__', str(origin))}[{', '.join(_type_text(a) for a in args)}]"
    return getattr(annotation, "__name__", str(annotation))


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model inside a field's type (list[SineSpec] -> SineSpec), if any."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return next((m for m in map(_model_in, get_args(annotation)) if m is not None), None)


# -- schema -------------------------------------------------------------------------------------------


class SchemaKind(str, Enum):
    """Files whose JSON Schema `spacectl schema` can print."""

    robot = "robot"
    scenario = "scenario"
    sweep = "sweep"


@app.command()
@_guarded
def schema(
    kind: Annotated[SchemaKind, typer.Argument(help="Which file's schema.")] = SchemaKind.robot,
) -> None:
    """Print the JSON Schema of a file kind (for editors and other tools).

    A scenario's schema is that of the document after every extends is applied (spacectl show).

    Example:  spacectl schema scenario > scenario.schema.json
    """
    if kind is SchemaKind.scenario:
        from .scenario import scenario_json_schema

        document = scenario_json_schema()
    else:
        from .sweep.spec import SweepFile  # the sweep package only for the commands that need it

        document = {SchemaKind.robot: RobotFile, SchemaKind.sweep: SweepFile}[kind].model_json_schema()
    typer.echo(json.dumps(document, indent=2))


# -- urdf, mjcf ---------------------------------------------------------------------------------------
# The exporters (spacectl/urdf.py, spacectl/mjcf.py) are imported lazily: only these commands need them.

_RobotArg = Annotated[Path, typer.Argument(metavar="ROBOT.yaml", help="Robot file.", show_default=False)]
_ExportOut = Annotated[Path, typer.Option("--out", "-o", metavar="FILE", help="File to write.", show_default=False)]


@app.command()
@_guarded
def urdf(robot: _RobotArg, output: _ExportOut) -> None:
    """Export a robot file as URDF; OUT is replaced atomically, never left half-written.

    Example:  spacectl urdf scenarios/robots/paper_dual_arm.yaml -o paper_dual_arm.urdf
    """
    from .urdf import robot_to_urdf

    _export(robot, output, robot_to_urdf)


@app.command()
@_guarded
def mjcf(
    robot: _RobotArg,
    output: _ExportOut,
    timestep: Annotated[float, typer.Option(min=1e-9, help="MuJoCo's RK4 step (s).")] = 0.001,
) -> None:
    """Export a robot file as MJCF for MuJoCo: zero gravity, no contacts, RK4, the dynamics spacectl computes.

    OUT is replaced atomically. A planar base moves on slide x, slide y and hinge z joints of its one body, a
    spatial base on a free joint; each slide and hinge joint has a motor.

    Example:  spacectl mjcf scenarios/robots/paper_dual_arm.yaml -o paper_dual_arm.xml
    """
    from .mjcf import robot_to_mjcf

    _export(robot, output, functools.partial(robot_to_mjcf, timestep=timestep))


def _export(robot: Path, output: Path, render: Callable[[RobotFile], str]) -> None:
    """Validate a robot file, render it and write OUT atomically."""
    _write_atomic(output, render(load_robot_file(robot)))
    typer.echo(f"wrote {output}")


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path`` (parents created).

    A new file gets the usual 0o666-minus-umask permissions (the kernel applies the umask); a replaced one
    keeps its own.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    keep = path.stat().st_mode & 0o7777 if path.exists() else None
    tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        if keep is not None:
            os.chmod(tmp, keep)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


# -- commands defined in other modules: run, compare, report, baseline, check, sweep -----------------------
from . import cli_check, cli_runs, cli_sweep  # noqa: E402,F401  (each registers its commands on app)

if __name__ == "__main__":
    # Run the app of the importable module `spacectl.cli` (not this `__main__` copy of it), so that
    # commands other modules register on `spacectl.cli.app` are there too.
    from spacectl.cli import main as _main

    _main()
