"""Reports of stored runs: ``collect`` (runs from the store, grouped by scenario, the shipped paper cases
identified by hash), ``tables`` and ``figures`` (what is shown), ``claims`` and ``paper_section`` (the paper's
Tables 4-5, Fig. 13 and Section 4.5 beside ours), ``render`` (jinja2 templates -> HTML or Markdown), and
``sweep``: a sweep store's report, with the same figures' style, templates' macros and writing.

The report reads the run store only; it never re-simulates.
"""

from __future__ import annotations

from .collect import BrokenRunsError, Collection, ReportError, collect
from .render import build_context, render, report_format, write_report

__all__ = [
    "BrokenRunsError",
    "Collection",
    "ReportError",
    "build_context",
    "collect",
    "render",
    "report_format",
    "write_report",
]
