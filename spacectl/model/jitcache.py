"""Point numba's on-disk cache at a folder keyed by a hash of the compiled kernels' sources only.

numba keys a cached function on its own file only, so a kernel that inlines a helper from another module
would keep stale machine code after that helper changes. The cache folder is therefore keyed on every
*kernel* module: those that define compiled functions and those whose globals the compiled code freezes
(``model``'s layout constants). Editing anything else (the CLI, the store, the reports, the schemas) keeps
the machine code; ``tests/test_jitcache.py`` checks that :data:`KERNEL_MODULES` covers what the kernels use.
Must run before any kernel module is imported.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["CACHE_DIR", "KERNEL_MODULES", "configure", "kernel_digest"]

KERNEL_MODULES = (
    "model/spatial.py",
    "model/tree.py",
    "model/entry.py",
    "model/kinematics.py",
    "model/dynamics.py",
    "sim/disturbances.py",
    "sim/integrators.py",
    "sim/trajectory.py",
    "sim/loop.py",
    "control/switching.py",
    "control/ctc.py",
    "control/ctc_smc.py",
    "control/tde_smc.py",
)
"""Package-relative paths of the modules whose source decides the compiled machine code."""

PACKAGE = Path(__file__).resolve().parents[1]


def kernel_digest() -> str:
    """sha256 (hex) over the paths and sources of :data:`KERNEL_MODULES`."""
    digest = hashlib.sha256()
    for name in KERNEL_MODULES:
        digest.update(name.encode())
        digest.update((PACKAGE / name).read_bytes())
    return digest.hexdigest()


def configure() -> Path:
    """Set numba.config.CACHE_DIR (unless NUMBA_CACHE_DIR is set) and return the folder used."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spacectl"
    folder = base / f"numba-{numba.__version__}-{kernel_digest()[:16]}"
    numba.config.CACHE_DIR = str(folder)
    return folder


CACHE_DIR = configure()
