"""The ``spacectl`` command line: a thin layer over the library.

Exit codes: 0 success, 1 unexpected internal error, 2 invalid input (every problem is printed as
``file:line:column: field: message``). ``SPACECTL_DEBUG=1`` shows tracebacks of internal errors.
"""

from __future__ import annotations

import functools
import json
import os
import tempfile
from collections.abc import Callable
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from pydantic import BaseModel

from .errors import Problem, SpacectlFileError, validate_model
from .robot_file import RobotFile
from .yamlio import Located, load_yaml

__all__ = ["app", "main"]

F = TypeVar("F", bound=Callable[..., Any])

app = typer.Typer(
    name="spacectl",
    help="Simulate and control multi-arm free-flying space robots.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def main() -> None:
    """Console-script entry point (``spacectl = "spacectl.cli:main"``)."""
    app(prog_name="spacectl")


def _debug() -> bool:
    return os.environ.get("SPACECTL_DEBUG", "") not in {"", "0"}


def _print_problems(problems: list[Problem]) -> None:
    for problem in problems:
        typer.echo(str(problem), err=True)


def _guarded(func: F) -> F:
    """Turn input problems into exit 2 and unexpected errors into one ``error:`` line and exit 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except SpacectlFileError as exc:
            _print_problems(exc.problems)
            raise typer.Exit(2) from None
        except (typer.Exit, typer.Abort, typer.TyperException):
            raise
        except Exception as exc:
            if _debug():
                raise
            reason = " ".join(str(exc).split()) or "no details"
            typer.echo(
                f"error: {type(exc).__name__}: {reason} (SPACECTL_DEBUG=1 shows a traceback)", err=True
            )
            raise typer.Exit(1) from None

    return wrapper  # type: ignore[return-value]


# -- validate -----------------------------------------------------------------------------------------

# File kinds `validate` knows, in detection order: (name, model, top-level keys that identify it).
_FILE_KINDS: list[tuple[str, type[BaseModel], frozenset[str]]] = [
    ("robot", RobotFile, frozenset({"base", "arms"})),
]


def _detect_kind(located: Located, path: Path) -> type[BaseModel]:
    """The model for a loaded file, chosen by its top-level keys (any identifying key is enough)."""
    keys = set(located.data)
    for _name, model, markers in _FILE_KINDS:
        if keys & markers:
            return model
    known = "; ".join(f"a {name} file has {', '.join(sorted(m))}" for name, _, m in _FILE_KINDS)
    line, column = located.position(())
    raise SpacectlFileError([Problem(str(path), line, column, "<root>", f"unrecognised file ({known})")])


def _validate_file(path: Path) -> BaseModel:
    """Load ``path``, recognise what kind of file it is and validate it."""
    located = load_yaml(path)
    return validate_model(_detect_kind(located, path), located, path)


@app.command()
@_guarded
def validate(
    files: Annotated[
        list[Path], typer.Argument(metavar="FILE", help="Robot files to check.", show_default=False)
    ],
) -> None:
    """Check robot files, reporting every problem as FILE:LINE:COLUMN: FIELD: MESSAGE.

    Prints "FILE: ok" for each valid file; exits 2 if any file has problems.

    Example:  spacectl validate scenarios/robots/*.yaml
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


# -- schema -------------------------------------------------------------------------------------------


class SchemaKind(str, Enum):
    """Files whose JSON Schema `spacectl schema` can print."""

    robot = "robot"


_SCHEMA_MODELS: dict[SchemaKind, type[BaseModel]] = {SchemaKind.robot: RobotFile}


@app.command()
@_guarded
def schema(
    kind: Annotated[SchemaKind, typer.Argument(help="Which file's schema.")] = SchemaKind.robot,
) -> None:
    """Print the JSON Schema of a file kind (for editors and other tools).

    Example:  spacectl schema robot > robot.schema.json
    """
    typer.echo(json.dumps(_SCHEMA_MODELS[kind].model_json_schema(), indent=2))


# -- urdf ---------------------------------------------------------------------------------------------
# The URDF exporter lives in spacectl/urdf.py (robot_to_urdf(spec: RobotFile) -> str), maintained
# separately; it is imported lazily so the rest of the CLI works without it.


@app.command()
@_guarded
def urdf(
    robot: Annotated[Path, typer.Argument(metavar="ROBOT.yaml", help="Robot file.", show_default=False)],
    output: Annotated[
        Path, typer.Option("--output", "-o", metavar="OUT", help="URDF file to write.", show_default=False)
    ],
) -> None:
    """Export a robot file as URDF; OUT is replaced atomically, never left half-written.

    Example:  spacectl urdf scenarios/robots/paper_dual_arm.yaml -o paper_dual_arm.urdf
    """
    spec = validate_model(RobotFile, load_yaml(robot), robot)
    from .urdf import robot_to_urdf

    _write_atomic(output, robot_to_urdf(spec))
    typer.echo(f"wrote {output}")


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _new_file_mode(path))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _new_file_mode(path: Path) -> int:
    """The existing file's permissions, else the usual 0o666 minus the umask (mkstemp uses 0o600)."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


if __name__ == "__main__":
    main()
