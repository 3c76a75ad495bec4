"""The sweep store: ``<out>/<sweep name>/``, a manifest, a row per run, and run directories where asked.

```
<out>/<sweep name>/
    sweep.json                  the manifest: the sweep file's sha256 and copy, the base scenario's and
                                robot's sha256, the controllers, the store mode, the axes, every sample
                                (id and axis values, a sample a line) and the fingerprint of all that
    sweep.yaml                  the sweep file as it was run
    base_scenario.yaml          the base scenario resolved (a sample's: it with the sample's values)
    sweep_provenance.json       versions, git commit, command, hashes: once for every run
    .lock                       held (flock) by the spacectl sweep running in it
    results/part-*.parquet      a row per run (spacectl.store.sweep_table), written by the parent in chunks
    <sample id>/<controller>/   a run directory (spacectl.store.runs), only with store: full (with its time
                                series) or for the runs --keep names: metrics.json, scenario.yaml,
                                provenance.json (with a "sweep" record: name, sample, values, fingerprint)
    summary.md                  the statistics per controller, and per sample up to 1,000 samples
```

Rows are written atomically per part and run directories atomically (:func:`spacectl.store.runs.write_run`),
so an interrupted sweep leaves only complete runs; a resumed sweep runs exactly the (sample, controller)
pairs without a sound run (no row, with ``store: full`` no sound folder, or a damaged folder:
:class:`~spacectl.store.runs.BrokenRun`), after checking that the sweep's fingerprint is the manifest's.
The manifest is written last and atomically: a folder where it is missing holds nothing that blocks a new
start (at most the copies written before it). A store of the older layout (a run directory per run, a
``summary.parquet``) is read the same way.

The manifest is read like every input file (:func:`read_manifest`): at most :data:`MAX_MANIFEST_BYTES`,
strict JSON, the shape checked by a pydantic model, every problem as ``sweep.json:line:column: field:
message``; then its values are checked against each other (the fingerprint against what it covers, the
axes against the samples) and, by :func:`run_problem`, against each run's provenance.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
from collections.abc import Hashable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, Protocol

from pydantic import BaseModel, ConfigDict, Field, StringConstraints

from .._version import __version__
from ..files.errors import Problem, SpacectlFileError, validate_model
from ..files.fileio import write_text_atomic
from ..files.names import MAX_NAME_LENGTH, NAME_PATTERN, is_plain_name
from .provenance import canonical_json, provenance, utc_now
from .runs import (
    PROVENANCE_FILE,
    BrokenRun,
    CorruptRunError,
    StoredRun,
    check_timeseries,
    has_run_files,
    read_run,
)
from .sweep_table import DamagedPart, stored_runs

__all__ = [
    "LOCK",
    "MANIFEST",
    "MAX_MANIFEST_BYTES",
    "Manifest",
    "StoreState",
    "SweepPlan",
    "SweepStoreError",
    "examine",
    "is_sweep_store",
    "open_sweep",
    "prepare",
    "read_manifest",
    "run_problem",
    "store_state",
    "sweep_dir",
    "sweep_fingerprint",
]

MANIFEST = "sweep.json"
SWEEP_COPY = "sweep.yaml"
LOCK = ".lock"
SUMMARY_PARQUET = "summary.parquet"
SUMMARY_MARKDOWN = "summary.md"
FORMAT_VERSION = 1
BASE_SCENARIO = "base_scenario.yaml"
SWEEP_PROVENANCE = "sweep_provenance.json"
_BEFORE_MANIFEST = (SWEEP_COPY, BASE_SCENARIO, SWEEP_PROVENANCE)  # what a start killed before the manifest leaves
MAX_MANIFEST_BYTES = 64 << 20
"""The largest manifest read or written (about 400,000 samples of two axes)."""


class SweepStoreError(ValueError):
    """The output directory cannot take this sweep (another sweep's, changed since, not a sweep store,
    another spacectl sweep running in it, not writable)."""


def sweep_dir(out: str | os.PathLike[str], name: str) -> Path:
    return Path(out) / name


def is_sweep_store(path: str | os.PathLike[str]) -> bool:
    return (Path(path) / MANIFEST).is_file()


def sweep_fingerprint(
    sweep_sha256: str,
    scenario_sha256: str,
    robot_sha256: str | None,
    controllers: Sequence[str],
    samples: Sequence[dict[str, Any]],
) -> str:
    """sha256 of what a sweep runs: the sweep file's, base scenario's and robot's hashes, the controllers
    and the samples (``{"id", "values"}``); the manifest records it and every run's provenance repeats it."""
    plan = {
        "sweep_sha256": sweep_sha256,
        "scenario_sha256": scenario_sha256,
        "robot_sha256": robot_sha256,
        "controllers": list(controllers),
        "samples": list(samples),
    }
    return hashlib.sha256(canonical_json(plan).encode()).hexdigest()


# -- the manifest, as a file to read -----------------------------------------------------------------


Sha256 = Annotated[str, StringConstraints(pattern=r"^[0-9a-f]{64}$")]
Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN, max_length=MAX_NAME_LENGTH)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class ManifestSample(_Strict):
    id: Name
    values: dict[str, Any]


class Manifest(_Strict):
    """``sweep.json``: what :meth:`SweepPlan.describe` records, with the store's format and its making."""

    format: Literal[1]
    name: Name
    description: str | None = None
    fingerprint: Sha256
    sweep_file: str
    sweep_sha256: Sha256
    scenario: str
    scenario_sha256: Sha256
    robot_sha256: Sha256 | None
    controllers: Annotated[list[Name], Field(min_length=1)]
    store: Literal["metrics", "full"]
    timeseries_every: Annotated[int, Field(ge=1)] | None
    grid: dict[str, Annotated[list[Any], Field(min_length=1)]]
    draws: dict[str, dict[str, Any]]
    seed: Annotated[int, Field(ge=0)]
    samples_per_point: Annotated[int, Field(ge=1)] | None
    samples: Annotated[list[ManifestSample], Field(min_length=1)]
    created_at: str
    spacectl_version: str

    def sample_items(self) -> list[dict[str, Any]]:
        """The samples as the manifest dumps them (``{"id", "values"}``), without pydantic's walk."""
        return [{"id": s.id, "values": s.values} for s in self.samples]

    def semantic_problems(self) -> list[tuple[tuple[Hashable, ...], str]]:
        """The values against each other: unique sample ids and controllers, each sample's values over
        the axes, and the fingerprint of what it covers."""
        problems: list[tuple[tuple[Hashable, ...], str]] = []
        if len(set(self.controllers)) != len(self.controllers):
            problems.append((("controllers",), "a controller is listed twice"))
        axes = [*self.grid, *self.draws]
        if set(self.grid) & set(self.draws):
            problems.append((("draws",), "an axis is both a grid axis and a draw"))
        samples = self.sample_items()
        expected = sorted(axes)
        seen: set[str] = set()
        for i, sample in enumerate(samples):
            values = sample["values"]
            if sample["id"] in seen:
                problems.append((("samples", i, "id"), f"sample id {sample['id']!r} repeats an earlier one"))
            seen.add(sample["id"])
            if sorted(values) != expected:
                problems.append((("samples", i, "values"), f"the values must be those of the axes ({', '.join(axes)})"))
            elif any(values[a] not in self.grid[a] for a in self.grid):
                problems.append((("samples", i, "values"), "a grid value is not among the grid's"))
            if len(problems) >= 20:
                return problems
        if problems:
            return problems
        found = sweep_fingerprint(self.sweep_sha256, self.scenario_sha256, self.robot_sha256, self.controllers, samples)
        if found != self.fingerprint:
            why = f"does not match what it covers (sha256 {found[:12]}): edited since it was written?"
            problems.append((("fingerprint",), why))
        return problems


def _plain_sample(sample: Any) -> bool:
    """Whether a sample of the JSON data is what :class:`ManifestSample` accepts (an ``id`` that is a name,
    ``values`` an object, nothing else): checked at C speed where the model would build an object per
    sample."""
    return (
        type(sample) is dict
        and len(sample) == 2
        and type(sample.get("id")) is str
        and type(sample.get("values")) is dict
        and is_plain_name(sample["id"])
    )


class _PlainSamples(Manifest):
    """The manifest whose samples :func:`_plain_sample` has found sound: the rest validated by the model, the
    samples kept as the JSON data has them (the same problems, without 100,000 model objects)."""

    samples: Annotated[list[Any], Field(min_length=1)]  # type: ignore[assignment]

    def sample_items(self) -> list[dict[str, Any]]:
        return self.samples


class _JsonText:
    """A JSON text and its data, with the (line, column) of any value: the :class:`~spacectl.files.errors.Positioned`
    of a JSON file, found only when a problem needs a place (values skipped by the C decoder)."""

    _decoder = json.JSONDecoder()

    def __init__(self, text: str, data: Any) -> None:
        self.text, self.data = text, data

    def position(self, loc: Sequence[Hashable], *, key: bool = False) -> tuple[int, int]:
        index = self._blank(0)
        try:
            for depth, part in enumerate(loc):
                found = self._child(index, part)
                if found is None:
                    break
                key_at, index = found
                if key and depth == len(loc) - 1 and key_at is not None:
                    index = key_at
                    break
        except (ValueError, IndexError):  # not where the decoder expected: the deepest place found
            pass
        line = self.text.count("\n", 0, index) + 1
        return line, index - (self.text.rfind("\n", 0, index) + 1) + 1

    def _blank(self, i: int) -> int:
        while i < len(self.text) and self.text[i] in " \t\r\n":
            i += 1
        return i

    def _child(self, i: int, part: Hashable) -> tuple[int | None, int] | None:
        """(index of the key or None, index of the value) of ``part`` in the object or array at ``i``."""
        opening = self.text[i]
        if opening not in "{[" or (opening == "[" and not isinstance(part, int)):
            return None
        i = self._blank(i + 1)
        n = 0
        while self.text[i] not in "}]":
            key_at = None
            if opening == "{":
                key_at = i
                name, i = self._decoder.raw_decode(self.text, i)
                i = self._blank(self._blank(i) + 1)  # past the ':'
                if name == part:
                    return key_at, i
            elif n == part:
                return None, i
            _, i = self._decoder.raw_decode(self.text, i)
            i = self._blank(i)
            if self.text[i] == ",":
                i = self._blank(i + 1)
            n += 1
        return None


def _reject_constant(token: str) -> Any:
    raise ValueError(f"{token} is not a JSON number")


def read_manifest(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The manifest of the sweep store at ``path``, checked (see the module's docstring); raises
    :class:`SpacectlFileError` with every problem found, each located in ``sweep.json``."""
    file = Path(path) / MANIFEST
    shown = str(file)

    def fail(message: str, line: int = 1, column: int = 1) -> SpacectlFileError:
        return SpacectlFileError([Problem(shown, line, column, "<root>", message)])

    try:
        size = file.stat().st_size
        if size > MAX_MANIFEST_BYTES:
            raise fail(f"{size} bytes, more than the {MAX_MANIFEST_BYTES >> 20} MiB a sweep manifest may have")
        text = file.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise fail(f"missing: {path} is not a sweep store") from None
    except UnicodeDecodeError as exc:
        raise fail(f"not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise fail(f"cannot be read ({exc.strerror or exc})") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise fail(f"invalid JSON: {exc.msg}", exc.lineno, exc.colno) from None
    except ValueError as exc:
        raise fail(f"invalid JSON: {exc}") from None
    except RecursionError:
        raise fail("invalid JSON: nested too deeply") from None
    if isinstance(data, dict) and not {"format", "fingerprint", "samples"} & set(data):
        raise fail("not a sweep manifest (it has none of format, fingerprint, samples)")
    samples = data.get("samples") if isinstance(data, dict) else None
    plain = isinstance(samples, list) and all(map(_plain_sample, samples))
    validate_model(_PlainSamples if plain else Manifest, _JsonText(text, data), shown)
    return data


def run_problem(manifest: dict[str, Any], sample: dict[str, Any], run: StoredRun) -> str | None:
    """Why a sound run directory is not the manifest's run of ``sample`` (its provenance's ``sweep`` record
    names another sweep, sample or values), or None."""
    record = run.provenance.get("sweep")
    if not isinstance(record, dict):
        return "no sweep record (not a run of this sweep)"
    expected = {"name": manifest["name"], "sample": sample["id"], "fingerprint": manifest["fingerprint"]}
    for key, value in expected.items():
        if record.get(key) != value:
            shown = json.dumps(record.get(key))[:40]
            return f"sweep.{key} {shown} disagrees with {MANIFEST} ({json.dumps(value)[:40]})"
    if canonical_json(record.get("values")) != canonical_json(sample["values"]):
        return f"sweep.values disagree with {MANIFEST}'s values of {sample['id']}"
    return None


def examine(path: Path, manifest: dict[str, Any], sample: dict[str, Any]) -> tuple[StoredRun | None, str | None]:
    """A sweep's run directory: (the run, None) when it is a sound run of ``sample``, (None, why not, as one
    located line) when it is damaged or another's, (None, None) when there is none."""
    if not has_run_files(path):
        return None, None
    try:
        run = read_run(path)
    except CorruptRunError as exc:
        return None, str(exc.broken[0])
    if (problem := run_problem(manifest, sample, run)) is not None:
        return None, str(BrokenRun(path, PROVENANCE_FILE, problem))
    if (broken := check_timeseries(path, run.metrics["samples"])) is not None:
        return None, str(broken)
    return run, None


# -- the store: its runs, its lock, its preparation ---------------------------------------------------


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


@dataclass
class StoreState:
    """The sweep's runs as the store holds them: ``stored`` (sound: a row of its dataset, or a run
    directory), ``damaged`` (a run directory that is not a sound run of this sweep, with the reason),
    ``damaged_parts`` (parts of the dataset that cannot be read: their runs count as missing), the rest
    missing."""

    stored: set[tuple[str, str]] = field(default_factory=set)
    damaged: dict[tuple[str, str], str] = field(default_factory=dict)
    damaged_parts: list[DamagedPart] = field(default_factory=list)


def run_folders(root: Path, man: dict[str, Any]) -> Iterator[tuple[dict[str, Any], str]]:
    """The (sample, controller) of the manifest ``man`` that have a folder in the store (one listing of the
    store, then of each sample folder found: a store of rows alone costs no look per run)."""
    try:
        present = {entry.name for entry in os.scandir(root) if entry.is_dir(follow_symlinks=False)}
    except OSError:
        return
    controllers = set(man["controllers"])
    for sample in man["samples"]:
        if sample["id"] not in present:
            continue
        try:
            inside = {entry.name for entry in os.scandir(root / sample["id"])}
        except OSError:
            continue
        for controller in man["controllers"]:
            if controller in inside and controller in controllers:
                yield sample, controller


def store_state(root: Path, man: dict[str, Any]) -> StoreState:
    """Every (sample id, controller) of the manifest ``man``: a sound run of it (a run directory, or with
    ``store: metrics`` a row of the dataset), a damaged one (its run directory: made again), or none."""
    state = StoreState()
    rows = stored_runs(root, state.damaged_parts, man["fingerprint"])
    for sample, controller in run_folders(root, man):
        run, problem = examine(root / sample["id"] / controller, man, sample)
        if run is not None:
            state.stored.add((sample["id"], controller))
        elif problem is not None:
            state.damaged[sample["id"], controller] = problem
    if man["store"] != "full":  # store: full needs each run's folder (its time series); metrics its row
        state.stored |= rows - set(state.damaged)
    return state


@contextlib.contextmanager
def _locked(root: Path) -> Iterator[None]:
    """Hold ``root/.lock`` (flock, released by the OS when the process ends); another holder: refused."""
    try:
        fd = os.open(root / LOCK, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise SweepStoreError(f"{root}: cannot take the sweep's lock ({exc.strerror or exc})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            by = f" (pid {holder})" if holder.isdigit() else ""
            raise SweepStoreError(
                f"{root} is being run by another spacectl sweep{by}: wait for it to end, or choose another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)


@contextlib.contextmanager
def open_sweep(sweep: SweepPlan, out: str | os.PathLike[str], resume: bool) -> Iterator[Path]:
    """The sweep's directory made ready (:func:`prepare`), locked for the block: a second ``spacectl sweep``
    of the same store is refused at once while this one runs."""
    root = sweep_dir(out, sweep.name)
    created = not root.exists()
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepStoreError(f"{root}: cannot be created ({exc.strerror or exc})") from None
    try:
        with _locked(root):
            prepare(sweep, out, resume)
            created = False  # it is a sweep store now: kept whatever happens next
            yield root
    finally:
        if created:  # refused before anything was written: the folder made for the lock goes too
            with contextlib.suppress(OSError):
                (root / LOCK).unlink()
                root.rmdir()


def manifest_text(doc: dict[str, Any]) -> str:
    """The manifest as written: indented, each sample on a line of its own (about 110 bytes a sample of two
    axes, where one value a line took 170)."""
    samples = doc["samples"]
    head = json.dumps({**doc, "samples": []}, indent=2, allow_nan=False)
    lines = ",\n".join("    " + json.dumps(sample, allow_nan=False) for sample in samples)
    head, tail = head.rsplit('"samples": []', 1)
    return f'{head}"samples": [\n{lines}\n  ]{tail}\n'


def prepare(sweep: SweepPlan, out: str | os.PathLike[str], resume: bool) -> Path:
    """The sweep's directory, with its manifest: new, or (``resume``) the same sweep's, checked unchanged.
    Callers that run the sweep hold its lock (:func:`open_sweep`)."""
    root = sweep_dir(out, sweep.name)
    if (root / MANIFEST).is_file():
        old = read_manifest(root)
        if not resume:
            done = len(store_state(root, old).stored)
            total = len(old["samples"]) * len(old["controllers"])
            raise SweepStoreError(
                f"{root} already holds the sweep {old['name']!r} ({done} of {total} runs stored): "
                "--resume runs the missing ones, or choose another --out"
            )
        if old["fingerprint"] != sweep.fingerprint():
            raise SweepStoreError(f"{root}: cannot resume, {_what_changed(old, sweep)}; run it to another --out")
        if not os.access(root, os.W_OK | os.X_OK):
            raise SweepStoreError(f"{root} is not writable")
        return root
    if root.exists() and any(not p.name.startswith(".") and p.name not in _BEFORE_MANIFEST for p in root.iterdir()):
        raise SweepStoreError(f"{root} exists and is not a sweep store (no {MANIFEST}); choose another --out")
    text = manifest_text(manifest(sweep))
    if len(text.encode()) > MAX_MANIFEST_BYTES:
        raise SweepStoreError(
            f"the sweep's manifest would be {len(text.encode()) >> 20} MiB, more than the "
            f"{MAX_MANIFEST_BYTES >> 20} MiB a sweep store's may have: split the sweep"
        )
    try:
        root.mkdir(parents=True, exist_ok=True)
        copy = sweep.path.read_bytes()
        if hashlib.sha256(copy).hexdigest() != sweep.file_sha256:
            raise SweepStoreError(f"{sweep.path} changed while it was checked: run the sweep again")
        write_text_atomic(root / SWEEP_COPY, copy.decode("utf-8"))
        _write_once(root, sweep)
        write_text_atomic(root / MANIFEST, text)  # last: a folder without it holds no sweep
    except OSError as exc:
        for name in _BEFORE_MANIFEST:
            with contextlib.suppress(OSError):
                (root / name).unlink()
        why = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (exc.strerror or str(exc))
        raise SweepStoreError(f"{root}: cannot write the sweep's manifest ({why}); nothing of it was kept") from None
    return root


def _write_once(root: Path, sweep: SweepPlan) -> None:
    """What every run of the sweep shares, stored once: the base scenario resolved (``base_scenario.yaml``:
    each sample's is it with the sample's values of the manifest) and the provenance (``sweep_provenance.json``:
    versions, git commit, command, the scenario's and robot's hashes, when it was started)."""
    document = getattr(sweep, "document", None)
    if document is None:
        return
    from ..files.yamlio import dump_yaml

    header = f"# The base scenario of the sweep {sweep.name!r}, resolved (self-contained), as run by spacectl.\n"
    write_text_atomic(root / BASE_SCENARIO, header + dump_yaml(document))
    robot_file = getattr(sweep, "robot_file", None)
    prov = provenance(document, wall_time=0.0, started_at=utc_now(), robot_file=robot_file)
    for key in ("wall_time", "compile_time"):  # a run's, in its row of the dataset
        prov.pop(key)
    write_text_atomic(root / SWEEP_PROVENANCE, json.dumps(prov, indent=2, allow_nan=False) + "\n")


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
