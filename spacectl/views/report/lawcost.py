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
        caption = " ".join(filter(None, (cost_note(doc), efficiency(doc))))
        tables.append(Table(title, caption, [COLUMNS[0]], list(COLUMNS[1:]), rows, anchor=f"cost-{doc['scenario']}"))
    return tables


def efficiency(doc: dict) -> str | None:
    """The paper's efficiency claim judged on a bench-law document: every TDE-SMC law cheaper per call (median)
    than every CTC and CTC-SMC one; None without a TDE-SMC and a model-based law to weigh it against."""
    tde = [c for c in doc["controllers"] if c["type"] == "tde_smc"]
    model_based = [c for c in doc["controllers"] if c["type"] in ("ctc", "ctc_smc")]
    if not tde or not model_based:
        return None
    holds = max(c["law"]["median_ns"] for c in tde) < min(c["law"]["median_ns"] for c in model_based)
    figures = ", ".join(f"{c['controller']} {c['law']['median_ns']:.0f} ns" for c in [*tde, *model_based])
    shares = ", ".join(f"{c['controller']} {100 * c['law_share']:.1f} %" for c in [*tde, *model_based])
    plant = (
        "The plant, not the law, takes most of a simulated step"
        if all(c["law_share"] < 0.5 for c in [*tde, *model_based])
        else "The law's share of a simulated step"
    )
    return (
        f'The paper\'s claim that the TDE-SMC is "simpler and more efficient" than the model-based laws, on these '
        f"figures (the law's median time per call: {figures}): {'holds' if holds else 'does not hold'}. {plant} "
        f"(the law's share: {shares})."
    )
