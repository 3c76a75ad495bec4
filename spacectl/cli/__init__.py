"""The ``spacectl`` command line: a thin layer over the library, assembled here from its command modules.

:mod:`spacectl.cli.app` makes the one typer app, exiting with the statuses of :mod:`spacectl.run.exits`
(0 success, 1 a run failed or an unexpected internal error, 2 invalid input, 3 a run already stored, 128 +
signal interrupted); each command module registers its commands on it: :mod:`~spacectl.cli.files`
(validate, show, list, schema, urdf, mjcf, import), :mod:`~spacectl.cli.runs` (run, compare, report),
:mod:`~spacectl.cli.sweep` (sweep), :mod:`~spacectl.cli.check` (baseline, check), :mod:`~spacectl.cli.bench`
(bench-law) and :mod:`~spacectl.cli.examples` (examples); :mod:`~spacectl.cli.shipped` lets every file
argument be a shipped name (``paper:case_c``). ``SPACECTL_DEBUG=1`` shows tracebacks of internal errors.
"""

from __future__ import annotations

import gc
import logging

from .app import app, show_file_warnings

# Each module registers its commands on app; the order of the imports is their order in --help.
# isort: off
from . import files, runs, sweep, check, bench, examples  # noqa: F401
# isort: on

__all__ = ["app", "main"]


def main() -> None:
    """Console-script entry point (``spacectl = "spacectl.cli:main"``). The library's log records (the
    compile notice) are the API's; the commands say the same on stderr in their own words."""
    logging.getLogger("spacectl").addHandler(logging.NullHandler())
    show_file_warnings()
    try:
        app(prog_name="spacectl")
    finally:
        # Leave every object to the end of the process: the interpreter's last collections would walk all
        # of numba's and pyarrow's objects on the way out (0.1-0.3 s). Files are closed by then.
        gc.freeze()


if __name__ == "__main__":
    main()
