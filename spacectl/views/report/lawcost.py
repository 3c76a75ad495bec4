"""The report's "Cost of each law" tables, from bench-law JSON files (``spacectl report --law-cost FILE``):
each law's ns per call, the plant's and the loop's ns per sample, beside the largest RMS error (Eq. 43) of
the reported run of that scenario and controller, so the paper's claim that its TDE-SMC is "simpler and
more efficient" is read next to the accuracy. The figures are the file's (measured by ``spacectl
bench-law`` on its machine, under its load, which the caption says); the report never measures."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from ...files.jsonio import load_json
from ...run.lawcost import COLUMNS, FORMAT, cost_note, cost_rows
from .collect import Collection, ReportError
from .tables import Cell, Row, Table

__all__ = ["law_cost_tables", "read_law_costs"]

MAX_BYTES = 1 << 20
"""The largest bench-law file read (a few kB per controller)."""


def read_law_costs(paths: Sequence[str | os.PathLike[str]]) -> list[dict]:
    """The bench-law documents of ``paths``: JSON problems located (SpacectlFileError), another kind of file a
    :class:`ReportError`."""
    docs = []
    for path in map(Path, paths):
        doc = load_json(path, MAX_BYTES).data
        if doc.get("format") != FORMAT or not isinstance(doc.get("controllers"), list):
            raise ReportError(f"--law-cost {path}: not a bench-law JSON file (spacectl bench-law --format json)")
        docs.append(doc)
    return docs


def law_cost_tables(docs: Sequence[dict], collection: Collection) -> list[Table]:
    """One table per bench-law document; the RMS column from the reported runs of its scenario (same name;
    marked * when their scenario hash is not the measured one's), else the file's own (from ``--runs``)."""
    tables = []
    for doc in docs:
        stored = {}
        for group in collection.groups:
            if group.name != doc["scenario"]:
                continue
            for run in group.runs:
                errors = (run.metrics or {}).get("rms_error") or {}
                if errors:
                    dof = max(errors, key=errors.__getitem__)
                    same = group.digest == doc.get("scenario_sha256")
                    stored[run.controller] = {"max_rms_error": errors[dof], "dof": dof, "same_scenario": same}
        for c in doc["controllers"]:
            c["accuracy"] = stored.get(c["controller"], c.get("accuracy"))
        rows = [Row([row[0]], [Cell(text) for text in row[1:]]) for row in cost_rows(doc)]
        title = f"Cost of each law: {doc['scenario']}"
        tables.append(
            Table(title, cost_note(doc), [COLUMNS[0]], list(COLUMNS[1:]), rows, anchor=f"cost-{doc['scenario']}")
        )
    return tables
