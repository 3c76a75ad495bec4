"""A sweep dataset's rows (:mod:`spacectl.store.sweep_table`) as stored runs, for ``baseline`` and ``check``.

Each stored row (ok or diverged) becomes a :class:`~spacectl.store.runs.StoredRun` at its place
``<sweep>/<sample>/<controller>`` (a place, not a folder): its ``metrics.json`` document rebuilt from the
row's columns (the DOFs in their stored order), its provenance the sweep's (``sweep_provenance.json``, stored once)
with the sample's record, and its scenario the sweep's base scenario (``base_scenario.yaml``, resolved) with the
sample's swept values set at their field paths, hashed as a run's resolved scenario is. So a baseline of a
sweep holds each sample's scenario once as the fields where it differs, and a check names the swept values
that changed. A run with a folder of its own (``store: full``, ``--keep``, a store written before the
dataset) is read from its folder instead.
"""

from __future__ import annotations

import copy
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..files.yamlio import load_yaml
from ..sim.result import Status
from .provenance import scenario_digest
from .runs import StoredRun
from .sweep import BASE_SCENARIO, SWEEP_PROVENANCE, read_manifest, run_folders
from .sweep_table import PER_DOF, DamagedPart, has_table, read_table

__all__ = ["RowRun", "dataset_runs"]


@dataclass(frozen=True)
class RowRun(StoredRun):
    """A run of a sweep's dataset: a :class:`StoredRun` whose scenario is its sample's (made on demand)."""

    document: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def scenario_document(self) -> dict:
        return self.document


def _metrics(row: dict[str, Any], columns: list[str], sample: str, controller: str) -> dict[str, Any]:
    """The ``metrics.json`` document of a row (``columns``: the table's, in their stored order)."""
    ok = row["status"] == Status.OK
    m: dict[str, Any] = {"scenario": sample, "controller": controller, "status": row["status"]}
    m["diverged_at"] = _number(row.get("diverged_at"))
    for name in PER_DOF:
        per = {c.partition(".")[2]: _number(row[c]) for c in columns if c.startswith(f"{name}.")}
        per = {d: v for d, v in per.items() if v is not None}
        if per or name in PER_DOF[:4]:
            m[name] = per if ok and per else None
    drift = {p: _number(row.get(f"momentum_drift.{p}")) for p in ("linear", "angular")}
    m["momentum_drift"] = drift if ok and None not in drift.values() else None
    for key in ("samples", "substeps"):
        if row.get(key) is not None:
            m[key] = int(row[key])
    for key in ("period", "chattering_hz", "settled_after"):
        if key in row:
            m[key] = _number(row[key])
    return m


def _number(value: Any) -> float | None:
    if value is None or (isinstance(value, float) and value != value):
        return None
    return float(value)


def _sample_document(base: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """The base scenario with the sample's values set at their field paths (as a sweep sets them)."""
    from ..scenario.overrides import resolve_path, set_at
    from ..schema.scenario import ScenarioFile

    document = copy.deepcopy(base)
    for path, value in values.items():
        set_at(document, resolve_path(document, path, ScenarioFile), value)
    return document


def dataset_runs(root: str | os.PathLike[str]) -> tuple[list[StoredRun], list[DamagedPart]]:
    """The stored runs of the sweep store ``root`` that its dataset holds without a folder of their own, in
    the manifest's order (none for a store without a dataset), and the parts that cannot be read."""
    root = Path(root)
    damaged: list[DamagedPart] = []
    if not has_table(root):
        return [], damaged
    man = read_manifest(root)
    table = read_table(root, damaged=damaged, fingerprint=man["fingerprint"])
    columns = table.column_names
    base = load_yaml(root / BASE_SCENARIO).data
    prov = json.loads((root / SWEEP_PROVENANCE).read_text(encoding="utf-8"))
    values = {s["id"]: s["values"] for s in man["samples"]}
    folders = {(s["id"], c) for s, c in run_folders(root, man)}
    documents: dict[str, tuple[dict[str, Any], str]] = {}
    found = []
    for row in table.to_pylist():
        sample, controller = row["sample"], row["controller"]
        if row["status"] not in (Status.OK, Status.DIVERGED) or (sample, controller) in folders:
            continue
        if sample not in documents:
            document = _sample_document(base, values[sample])
            documents[sample] = document, scenario_digest(document)
        document, sha = documents[sample]
        record = {"name": man["name"], "sample": sample, "values": values[sample], "fingerprint": man["fingerprint"]}
        provenance = {**prov, "scenario_sha256": sha, "wall_time": row.get("wall_time"), "sweep": record}
        metrics = _metrics(row, columns, sample, controller)
        found.append(RowRun(root / sample / controller, metrics, provenance, document=document))
    order = {(s["id"], c): i for i, s in enumerate(man["samples"]) for c in man["controllers"]}
    return sorted(found, key=lambda run: order.get((run.scenario, run.controller), len(order))), damaged
