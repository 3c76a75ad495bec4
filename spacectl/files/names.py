"""Names that become folder and file names: a scenario's, a controller's, a robot's, a sweep's; and a law's
signal's, which becomes a column name.

Both the file schemas (:mod:`spacectl.schema`, which refuse any other name in a file) and the run store
(:mod:`spacectl.store.runs`, which refuses to make a run directory of any other name) read them here.
"""

from __future__ import annotations

import re

__all__ = ["MAX_NAME_LENGTH", "NAME_PATTERN", "SIGNAL_NAME", "is_plain_name"]

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"  # scenario, controller, robot names: folder names, XML names
MAX_NAME_LENGTH = 128  # a folder name is at most 255 bytes, and the store adds prefixes and suffixes to it

_NAME = re.compile(NAME_PATTERN)
SIGNAL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
"""A signal's name: a word, as it becomes a column ``sig.<name>.<dof>`` and ``compare --metric sig.<name>``
(read here, where ``compare`` finds it without importing the compiled laws)."""


def is_plain_name(name: str) -> bool:
    """Whether ``name`` may name a folder of the run store (:data:`NAME_PATTERN`, :data:`MAX_NAME_LENGTH`)."""
    return bool(_NAME.fullmatch(name)) and len(name) <= MAX_NAME_LENGTH
