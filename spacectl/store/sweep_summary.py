"""The table of a sweep by sample: its manifest's runs, each from the sweep's dataset
(:mod:`spacectl.store.sweep_table`) or its run folder, and the Markdown summary.

One row per (sample, controller) of the manifest: ``sample``, ``controller``, one column per axis (its
path), ``status`` (ok, diverged, error: not stored, with the reason in ``error``, corrupt: a broken run
directory, :class:`spacectl.store.runs.BrokenRun`, its located reason in ``error``, or missing: not run yet),
``diverged_at`` (s), ``max_rms_error`` (the largest of the DOFs' RMS errors, Eq. 43, m or rad), and the
dataset's other columns: ``<indicator>.<dof>`` for every indicator, ``max_<indicator>`` (its largest value
over the DOFs), ``wall_time`` (s, the simulation), the scalars (a run stored before an indicator: null). A
diverged run has no indicator values (null), never NaN numbers standing for them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..files.fileio import write_text_atomic
from ..sim.metrics import INDICATORS as ALL_INDICATORS
from ..sim.metrics import sci
from ..sim.result import Status
from .sweep import SUMMARY_MARKDOWN, SUMMARY_PARQUET, examine, read_manifest, run_folders
from .sweep_table import DamagedPart, read_table, run_row
from .sweep_table import prismatic as sweep_table_prismatic

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "CONTROLLER_COLUMNS",
    "SUMMARY_COLUMNS",
    "SWEPT",
    "controller_table",
    "markdown",
    "status_counts",
    "summary_frame",
    "write_summary",
]

CONTROLLER_COLUMNS = ("controller", "runs", "ok", "diverged", "failed", "missing", "corrupt", "median", "p25", "p75")
CONTROLLER_COLUMNS += ("min", "max")
"""The columns of :func:`controller_table`, in the order the summaries show them."""
SUMMARY_COLUMNS = ("diverged_at", "max_rms_error")
"""The runs' columns the summary (``summary.md``, the table per controller) reads, besides the place, the
axes, ``status`` and ``error``."""
MARKDOWN_SAMPLES = 1000
"""The most samples ``summary.md`` lists one by one."""
INDICATORS = ("rms_error", "rms_input", "peak_error", "final_error")
SWEPT = tuple(i.name for i in ALL_INDICATORS if i.name not in INDICATORS)
"""The indicators of a sliding-mode study (:mod:`spacectl.sim.metrics`), each with its ``max_`` column."""


def summary_frame(
    root: str | os.PathLike[str],
    errors: Mapping[tuple[str, str], str] | None = None,
    columns: Iterable[str] | None = None,
    *,
    prefixes: Sequence[str] = (),
    manifest: dict[str, Any] | None = None,
) -> pd.DataFrame:
    """The sweep's table, from its manifest, its dataset (:mod:`spacectl.store.sweep_table`) and its run
    directories (a store written before the dataset, ``store: full``, ``--keep``); ``errors``: runs that
    failed just now; ``columns``: only these of the runs' columns (besides the place, the axes, ``status``
    and ``error``) and those that start with one of ``prefixes`` (``"rms_error."``: every DOF's), all when
    None; ``manifest``: the store's, when the caller has read it (:func:`~spacectl.store.sweep.read_manifest`).
    ``attrs``: ``axes``, ``name``, ``prismatic`` and ``damaged_parts`` (one located line per part of the
    dataset that cannot be read: its runs show as missing)."""
    import pandas as pd

    root = Path(root)
    man = read_manifest(root) if manifest is None else manifest
    axes = [*man["grid"], *man["draws"]]
    controllers = list(man["controllers"])
    samples = man["samples"]
    skeleton: dict[str, list[Any]] = {
        "sample": [s["id"] for s in samples for _ in controllers],
        "controller": controllers * len(samples),
    }
    for axis in axes:  # numbers as floats; anything else (a list of gains, a string) as its YAML text
        values = [s["values"].get(axis) for s in samples]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
            values = [json.dumps(v) for v in values]
        skeleton[axis] = [v for v in values for _ in controllers]
    frame = pd.DataFrame(skeleton)
    wanted = None if columns is None else ["error", *columns]
    damaged: list[DamagedPart] = []
    rows = read_table(root, wanted, damaged=damaged, fingerprint=man["fingerprint"], prefixes=prefixes).to_pandas()
    rows = rows.drop(columns=[a for a in axes if a in rows])
    prismatic = set(sweep_table_prismatic(root))
    folders = []  # a run's folder, where there is one, says what it is (sound: the same numbers as its row)
    for sample, controller in run_folders(root, man):
        row = {"sample": sample["id"], "controller": controller}
        row.update(_run_columns(root / sample["id"] / controller, None, man, sample, prismatic))
        if row["status"] != Status.MISSING:
            folders.append(row)
    if folders:
        found = pd.DataFrame(folders)
        keys = set(zip(found["sample"], found["controller"], strict=True))
        rows = rows[[k not in keys for k in zip(rows["sample"], rows["controller"], strict=True)]]
        rows = pd.concat([rows, found], ignore_index=True) if len(rows) else found
        if wanted is not None:
            kept = {"sample", "controller", "status", *wanted}
            rows = rows[[c for c in rows.columns if c in kept or (prefixes and c.startswith(tuple(prefixes)))]]
    frame = frame.merge(rows, on=["sample", "controller"], how="left", sort=False) if len(rows) else frame
    for column in ("status", "error", "diverged_at", "max_rms_error"):
        if column not in frame:
            frame[column] = None
    frame["status"] = frame["status"].astype(object).where(frame["status"].notna(), Status.MISSING.value)
    frame["error"] = frame["error"].astype(object).where(frame["error"].notna(), None)
    frame["diverged_at"] = frame["diverged_at"].astype(object).where(frame["diverged_at"].notna(), None)
    if errors:  # failures not in the dataset (a caller's own)
        said = (frame["sample"] + "/" + frame["controller"]).map({f"{s}/{c}": e for (s, c), e in errors.items()})
        at = said.notna() & (frame["status"] == Status.MISSING)
        frame.loc[at, "status"] = Status.ERROR.value
        frame.loc[at, "error"] = said[at]
    frame.attrs["axes"] = axes
    frame.attrs["name"] = man["name"]
    frame.attrs["prismatic"] = sorted(prismatic)  # DOFs that are lengths (m, N), as the runs' metrics name them
    frame.attrs["damaged_parts"] = [str(d) for d in damaged]
    return frame


_STORED = (Status.OK.value, Status.DIVERGED.value)


def _run_columns(
    path: Path, error: str | None, man: dict[str, Any], sample: dict[str, Any], prismatic: set[str]
) -> dict[str, Any]:
    """A run's row; ``prismatic`` collects the prismatic DOFs its metrics name."""
    none = {"diverged_at": None, "max_rms_error": None, **{f"max_{name}": None for name in SWEPT}}
    stored, problem = examine(path, man, sample)
    if problem is not None:
        return {"status": Status.CORRUPT.value, "error": problem, **none}
    if stored is None:
        return {"status": (Status.ERROR if error else Status.MISSING).value, "error": error, **none}
    m, prov = stored.metrics, stored.provenance
    prismatic.update(m.get("prismatic", ()))
    row = run_row(
        sample["id"], path.name, {}, {}, m["status"], m, None, prov.get("wall_time"), prov.get("compile_time")
    )
    return {**none, **{k: v for k, v in row.items() if k not in ("sample", "controller")}}  # the dataset's columns


def status_counts(status: pd.Series) -> dict[str, int]:
    """A controller's runs by what became of them: runs, ok, diverged, failed, missing, corrupt."""
    counts = {"runs": len(status)}
    for name, kind in (("ok", Status.OK), ("diverged", Status.DIVERGED), ("failed", Status.ERROR)):
        counts[name] = int((status == kind).sum())
    for kind in (Status.MISSING, Status.CORRUPT):
        counts[kind.value] = int((status == kind).sum())
    return counts


def controller_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Per controller: runs, ok, diverged, failed, missing, and the spread of max_rms_error over ok runs."""
    import pandas as pd

    rows = []
    for controller, runs in frame.groupby("controller", sort=False):
        status = runs["status"]
        ok = runs.loc[status == Status.OK, "max_rms_error"].astype(float)
        rows.append(
            {
                "controller": controller,
                **status_counts(status),
                "median": ok.median() if len(ok) else None,
                "p25": ok.quantile(0.25) if len(ok) else None,
                "p75": ok.quantile(0.75) if len(ok) else None,
                "min": ok.min() if len(ok) else None,
                "max": ok.max() if len(ok) else None,
            }
        )
    return pd.DataFrame(rows)


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and value != value):
        return ""
    if isinstance(value, float):
        return sci(value)
    return str(value)


def _md_table(header: list[str], rows: list[list[str]], right: set[str]) -> str:
    rule = ["---:" if h in right else "---" for h in header]
    return "\n".join("| " + " | ".join(cells) + " |" for cells in [header, rule, *rows]) + "\n"


def markdown(frame: pd.DataFrame) -> str:
    """The summary as Markdown: per controller, then per sample (max RMS error per controller)."""
    per = controller_table(frame)
    header = list(CONTROLLER_COLUMNS)
    text = [
        f"# Sweep {frame.attrs.get('name', '')}: metrics by sample\n",
        "Max RMS error = the largest RMS tracking error (Eq. 43) over the DOFs (m or rad), over ok runs.\n",
        _md_table(header, [[_cell(r[h]) for h in header] for r in per.to_dict("records")], set(header[1:])),
    ]
    axes = list(frame.attrs.get("axes", []))
    controllers = list(dict.fromkeys(frame["controller"]))
    samples = frame["sample"].nunique()
    if samples > MARKDOWN_SAMPLES:
        text.append(
            f"\n{samples} samples: more than the {MARKDOWN_SAMPLES} this page lists one by one; every run's row "
            "is in the sweep's dataset (results/), and spacectl compare shows the worst sample per controller.\n"
        )
        return "\n".join(text)
    rows = []
    for sample, runs in frame.groupby("sample", sort=True):
        first = runs.iloc[0]
        cells = [str(sample), *(f"{first[a]:.6g}" if isinstance(first[a], float) else str(first[a]) for a in axes)]
        by = {r["controller"]: r for r in runs.to_dict("records")}
        for c in controllers:
            r = by.get(c)
            if r is None:
                cells.append("")
            elif r["status"] == Status.OK:
                cells.append(_cell(r["max_rms_error"]))
            elif r["status"] == Status.DIVERGED:
                cells.append(f"diverged at t={r['diverged_at']:g} s" if r["diverged_at"] is not None else "diverged")
            else:
                cells.append(r["status"])
        rows.append(cells)
    text += ["\n## Max RMS error by sample\n", _md_table(["sample", *axes, *controllers], rows, set(controllers))]
    return "\n".join(text)


def write_summary(root: str | os.PathLike[str], errors: Mapping[tuple[str, str], str] | None = None) -> pd.DataFrame:
    """Write ``summary.md`` in the sweep directory (atomically) and return the table it is written from (the
    runs' :data:`SUMMARY_COLUMNS` alone, whatever the number of runs); the runs' rows are the dataset's
    (``results/``). A ``summary.parquet`` of a store written before the dataset is removed: it would no
    longer hold the runs made since."""
    root = Path(root)
    frame = summary_frame(root, errors, SUMMARY_COLUMNS)
    (root / SUMMARY_PARQUET).unlink(missing_ok=True)
    write_text_atomic(root / SUMMARY_MARKDOWN, markdown(frame))
    return frame
