"""Point numba's on-disk cache at a folder keyed by a hash of spacectl's own sources.

numba keys a cached function on its own file only, so a kernel that inlines a helper from another module
would keep stale machine code after that helper changes. Keying the whole cache on every source file
makes any edit start a fresh cache. Must run before any kernel module is imported.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def configure() -> Path:
    """Set numba.config.CACHE_DIR (unless NUMBA_CACHE_DIR is set) and return the folder used."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    package = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for source in sorted(package.rglob("*.py")):
        digest.update(source.relative_to(package).as_posix().encode())
        digest.update(source.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spacectl"
    folder = base / f"numba-{numba.__version__}-{digest.hexdigest()[:16]}"
    numba.config.CACHE_DIR = str(folder)
    return folder


CACHE_DIR = configure()
