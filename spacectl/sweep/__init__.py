"""Sweeps and Monte Carlo studies: grids and seeded draws over scenario fields, run on any executor, resumable.

:mod:`spacectl.sweep_file` (the sweep file) -> ``expand`` (samples, every path and value checked) -> ``execute``
(the missing runs on a :mod:`spacectl.runner` executor; ``worker`` makes and stores each) -> ``store`` (the
layout and manifest) -> ``summary`` (Parquet, Markdown); the report is :mod:`spacectl.report.sweep`.
"""

from __future__ import annotations

from .execute import SweepResult, run_sweep
from .expand import Sample, Sweep, load_sweep
from .store import SweepStoreError, is_sweep_store

__all__ = ["Sample", "Sweep", "SweepResult", "SweepStoreError", "is_sweep_store", "load_sweep", "run_sweep"]
