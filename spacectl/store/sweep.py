"""The sweep store: ``<out>/<sweep name>/``, a manifest, and one run directory per sample and controller.

```
<out>/<sweep name>/
    sweep.json                  the manifest: the sweep file's sha256 and copy, the base scenario's and
                                robot's sha256, the controllers, the store mode, the axes, every sample
                                (id and axis values) and the fingerprint of all that
    sweep.yaml                  the sweep file as it was run
    <sample id>/<controller>/   a run directory (spacectl.store.runs): metrics.json, scenario.yaml (the
                                sample's resolved scenario), provenance.json (with a "sweep" record:
                                name, sample, values, fingerprint), timeseries.parquet with store: full
    summary.parquet             one row per sample and controller: axis values, status, metrics
    summary.md                  the same, aggregated per controller, and per sample
```

Run directories appear atomically (:func:`spacectl.store.runs.write_run`), so an interrupted sweep leaves only
complete runs; a resumed sweep runs exactly the (sample, controller) pairs without one, after checking that
the sweep's fingerprint is the manifest's.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any, Protocol

from .._version import __version__
from ..files.fileio import write_text_atomic
from .provenance import utc_now
from .runs import is_run_dir

__all__ = [
    "MANIFEST",
    "SweepPlan",
    "SweepStoreError",
    "is_sweep_store",
    "prepare",
    "read_manifest",
    "stored_runs",
    "sweep_dir",
]

MANIFEST = "sweep.json"
SWEEP_COPY = "sweep.yaml"
SUMMARY_PARQUET = "summary.parquet"
SUMMARY_MARKDOWN = "summary.md"
FORMAT_VERSION = 1


class SweepStoreError(ValueError):
    """The output directory cannot take this sweep (another sweep's, changed since, not a sweep store)."""


def sweep_dir(out: str | os.PathLike[str], name: str) -> Path:
    return Path(out) / name


def is_sweep_store(path: str | os.PathLike[str]) -> bool:
    return (Path(path) / MANIFEST).is_file()


def read_manifest(path: str | os.PathLike[str]) -> dict[str, Any]:
    return json.loads((Path(path) / MANIFEST).read_text(encoding="utf-8"))


class SweepPlan(Protocol):
    """What the store needs of a sweep (:class:`spacectl.run.expand.Sweep` is one): its identity, its samples'
    ids, its controllers and the description its manifest records."""

    name: str
    path: Path
    scenario_path: Path
    file_sha256: str
    scenario_sha256: str
    robot_sha256: str | None
    controllers: tuple[str, ...]

    @property
    def sample_ids(self) -> tuple[str, ...]: ...

    def fingerprint(self) -> str: ...

    def describe(self) -> dict[str, Any]: ...


def manifest(sweep: SweepPlan) -> dict[str, Any]:
    """The manifest: the store's format, what the sweep describes of itself, when and by what it was made."""
    return {"format": FORMAT_VERSION, **sweep.describe(), "created_at": utc_now(), "spacectl_version": __version__}


def stored_runs(root: Path, sweep: SweepPlan) -> set[tuple[str, str]]:
    """The (sample id, controller) pairs with a complete run directory."""
    return {(i, c) for i in sweep.sample_ids for c in sweep.controllers if is_run_dir(root / i / c)}


def prepare(sweep: SweepPlan, out: str | os.PathLike[str], resume: bool) -> Path:
    """The sweep's directory, with its manifest: new, or (``resume``) the same sweep's, checked unchanged."""
    root = sweep_dir(out, sweep.name)
    if (root / MANIFEST).is_file():
        old = read_manifest(root)
        if not resume:
            done = len(stored_runs(root, sweep))
            total = len(sweep.sample_ids) * len(sweep.controllers)
            raise SweepStoreError(
                f"{root} already holds the sweep {old.get('name')!r} ({done} of {total} runs stored): "
                "--resume runs the missing ones, or choose another --out"
            )
        if old.get("fingerprint") != sweep.fingerprint():
            raise SweepStoreError(f"{root}: cannot resume, {_what_changed(old, sweep)}; run it to another --out")
        return root
    if root.exists() and any(not p.name.startswith(".") for p in root.iterdir()):
        raise SweepStoreError(f"{root} exists and is not a sweep store (no {MANIFEST}); choose another --out")
    root.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(sweep.path, root / SWEEP_COPY)
    write_text_atomic(root / MANIFEST, json.dumps(manifest(sweep), indent=2, allow_nan=False) + "\n")
    return root


def _what_changed(old: dict[str, Any], sweep: SweepPlan) -> str:
    """Why a stored sweep is not this one, in words."""
    if old.get("sweep_sha256") != sweep.file_sha256:
        then, now = str(old.get("sweep_sha256"))[:12], sweep.file_sha256[:12]
        return f"the sweep file changed since the sweep was started (sha256 {then} then, {now} now)"
    if old.get("scenario_sha256") != sweep.scenario_sha256:
        return f"the scenario {sweep.scenario_path} (or a file it extends) changed since the sweep was started"
    if old.get("robot_sha256") != sweep.robot_sha256:
        return "the robot file changed since the sweep was started"
    return "the sweep expands to other samples than it did (another spacectl version?)"
