"""The one typer app every command module registers on, and what the commands share: input problems as exit 2,
interrupts as 130, an unexpected error as one ``error:`` line and exit 1 (:func:`guarded`), usage errors,
the console for tables, the ``--grace`` option of ``run`` and ``sweep`` (:data:`Grace`).

Exit codes: the table of :mod:`spacectl.run.exits` (0 success, 1 a run diverged or failed or an unexpected
internal error, 2 invalid input, every problem printed as ``file:line:column: field: message``, 3 a run
already stored, 128 + signal interrupted), which ``spacectl --help`` prints. ``SPACECTL_DEBUG=1`` shows
tracebacks of internal errors.
"""

from __future__ import annotations

import functools
import os
import signal
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer

from ..files.errors import Problem, SpacectlFileError, exception_line, one_line
from ..files.fileio import UnusablePathError
from ..run.exits import Exit, help_text, interrupted

if TYPE_CHECKING:
    from rich.console import Console

__all__ = ["Grace", "app", "console", "debug", "guarded", "print_problems", "show_file_warnings", "usage_error"]

F = TypeVar("F", bound=Callable[..., Any])

app = typer.Typer(
    name="spacectl",
    help=f"Simulate and control multi-arm free-flying space robots.\n\n{help_text()}",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

Grace = Annotated[
    float,
    typer.Option(
        "--grace",
        min=0.0,
        metavar="SECONDS",
        help="After SIGINT or SIGTERM, how long the runs in progress may go on before they are abandoned "
        "(fit it to a batch scheduler's kill wait, e.g. Slurm's KillWait).",
    ),
]
"""``--grace SECONDS`` (default :data:`~spacectl.run.interrupts.GRACE`), as ``run`` and ``sweep`` take it."""


def _flags_as_flags() -> None:
    """Show a boolean flag as a flag and an argument by its metavar, not as ``<bool>`` or ``<list[Path]>``
    (typer's rich help prints the Python type in its type column)."""
    from typer.core import TyperArgument, TyperOption

    option_type = TyperOption.display_type_rich
    TyperOption.display_type_rich = lambda self, ctx: None if self.is_flag else option_type(self, ctx)
    TyperArgument.display_type_rich = lambda self, ctx: None


_flags_as_flags()


def _print_version(value: bool) -> None:
    if value:
        from .._version import __version__

        typer.echo(f"spacectl {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_print_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Simulate and control multi-arm free-flying space robots."""


def debug() -> bool:
    return os.environ.get("SPACECTL_DEBUG", "") not in {"", "0"}


def print_problems(problems: list[Problem]) -> None:
    for problem in problems:
        typer.echo(str(problem), err=True)


def show_file_warnings() -> None:
    """Print an input file's warnings (a leniency of a URDF file, :class:`~spacectl.formats.file_tree.
    RobotFileWarning`) as one ``warning: file:line:column: field: message`` line on stderr; others as Python
    prints them."""
    import warnings

    from ..formats.file_tree import RobotFileWarning

    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, RobotFileWarning):
            typer.echo(f"warning: {one_line(str(message))}", err=True)
        else:
            shown(message, category, filename, lineno, file, line)

    warnings.showwarning = show


def guarded(func: F) -> F:
    """Turn input problems and outputs that cannot be written into exit 2, an interrupt outside the runs into
    exit 130 and unexpected errors into one ``error:`` line and exit 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except SpacectlFileError as exc:
            print_problems(exc.problems)
            raise typer.Exit(Exit.INVALID) from None
        except (typer.Exit, typer.Abort, typer.TyperException):
            raise
        except UnusablePathError as exc:  # an output that cannot be written (--out loop/r.html): nothing was
            raise usage_error(str(exc)) from None
        except BrokenPipeError:  # the reader left (spacectl examples | head): stop quietly, as cat does
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nothing more to flush at exit
            raise typer.Exit(interrupted(signal.SIGPIPE)) from None
        except KeyboardInterrupt:  # before any run started (runs trap the signal: spacectl.run.interrupts)
            typer.echo("interrupted: nothing was written", err=True)
            raise typer.Exit(interrupted(signal.SIGINT)) from None
        except Exception as exc:
            if debug():
                raise
            typer.echo(f"error: {exception_line(exc)} (SPACECTL_DEBUG=1 shows a traceback)", err=True)
            raise typer.Exit(Exit.FAILED) from None

    return wrapper  # type: ignore[return-value]


def usage_error(message: str) -> typer.Exit:
    """Print one ``error:`` line and return the exit-2 exception to raise."""
    typer.echo(f"error: {one_line(message)}", err=True)
    return typer.Exit(Exit.INVALID)


def console() -> Console:
    from rich.console import Console

    tty = sys.stdout.isatty()
    sized = tty or os.environ.get("COLUMNS", "").isdigit()  # rich reads COLUMNS itself
    return Console(file=sys.stdout, width=None if sized else 250, highlight=False, soft_wrap=not tty)
