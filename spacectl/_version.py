"""The installed package's version, from its metadata (one place for the API, provenance and reports)."""

from __future__ import annotations

from importlib import metadata

__all__ = ["__version__"]

try:
    __version__ = metadata.version("spacectl")
except metadata.PackageNotFoundError:  # the sources without an install
    __version__ = "0+unknown"
