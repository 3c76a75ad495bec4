"""What a closed-loop run gives: :class:`RunResult`, and :class:`Status`, what became of any run.

Apart from the loop (:mod:`spacectl.sim.loop`) so that reading, comparing and reporting stored runs needs
neither numba nor the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from ..model.coordinates import configuration_names, coordinate_unit, dof_units, joint_of

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SERIES", "SIGNAL_PREFIX", "RunResult", "SignalSeries", "Status", "series_columns", "signal_unit"]

SERIES = ("q_d", "q", "dq_d", "dq", "F", "e")
"""The time series of a run after ``t``, in the order of their columns: ``q_d.<c>``, ``q.<c>`` per
configuration coordinate, then ``dq_d.<d>``, ``dq.<d>``, ``F.<d>``, ``e.<d>`` per DOF; then, where the
scenario has them, the measurements ``q_m.<c>``, ``dq_m.<d>`` (a ``sensors:`` section) and the law's input
``F_cmd.<d>`` (an ``actuators:`` section; ``F`` is then what the plant received)."""


SIGNAL_PREFIX = "sig."
"""The columns of a law's signals: ``sig.<name>.<d>`` per DOF, ``sig.<name>`` for a scalar, after ``e.<d>``."""


@dataclass(frozen=True)
class SignalSeries:
    """A signal the law wrote (:mod:`spacectl.control.signals`), one value per sampling instant: ``values`` of
    shape (samples, DOFs) for a per-DOF signal, (samples,) for a scalar; ``unit`` one symbol, or
    ``{"linear": .., "rotational": ..}`` for a per-DOF signal whose unit is that of its DOF."""

    name: str
    values: np.ndarray
    unit: str | dict[str, str]

    @property
    def per_dof(self) -> bool:
        return self.values.ndim == 2


def signal_unit(unit: str | dict[str, str], dof: str | None, prismatic: tuple[str, ...] | list[str] = ()) -> str:
    """The unit of a signal on a DOF (its length or rotation unit), or the signal's one unit."""
    if isinstance(unit, str):
        return unit
    if dof is None:
        return f"{unit['linear']} | {unit['rotational']}"
    return unit["linear"] if dof_units(dof, joint_of(dof, prismatic))[0] == "m" else unit["rotational"]


class Status(str, Enum):
    """What became of a run: the one set of statuses the loop, ``metrics.json``, the stores, the sweep
    summary, the Python API and the CLI all say (each a plain string, as it is written in the files)."""

    OK = "ok"  # simulated to the end with the tracking error below max_error (the loop)
    DIVERGED = "diverged"  # the tracking error passed max_error: stored, without indicators (the loop)
    ERROR = "error"  # could not be made or stored: nothing of it is stored, the outcome says why
    EXISTS = "exists"  # already in the store, and not forced: left as it was
    NOT_RUN = "not run"  # an interrupt came before it started
    ABANDONED = "abandoned"  # an interrupt stopped it while it ran: nothing of it is stored
    MISSING = "missing"  # a sweep's run not made yet (the sweep summary)
    CORRUPT = "corrupt"  # a broken run directory (spacectl.store.runs.BrokenRun; the sweep summary)

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)

    @property
    def stored(self) -> bool:
        """Whether a run of this status was made and is in the store (ok or diverged)."""
        return self in (Status.OK, Status.DIVERGED)


@dataclass(frozen=True)
class RunResult:
    """One closed-loop run: sampled time series (one row per sampling instant), status and bookkeeping."""

    scenario: str
    controller: str
    dof_names: tuple[str, ...]
    period: float
    substeps: int
    status: Status
    diverged_at: float | None
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_d: np.ndarray
    dq_d: np.ndarray
    F: np.ndarray
    e: np.ndarray
    momentum_residual: np.ndarray
    wall_time: float  # the simulation itself
    compile_time: float = 0.0  # compiling or loading the loop from numba's cache, before it
    reason: str | None = None  # why a diverged run stopped, when the loop knows more than the time
    prismatic: tuple[str, ...] = ()  # the robot's prismatic DOFs (m, m/s, N); every other joint turns
    q_m: np.ndarray | None = None  # what the controller read (a sensors: section), else None
    dq_m: np.ndarray | None = None
    F_cmd: np.ndarray | None = None  # what the law asked for (an actuators: section; F is what the plant got)
    signals: tuple[SignalSeries, ...] = field(default=(), repr=False)  # what the law showed of its insides

    def signal(self, name: str) -> SignalSeries:
        """The law's signal ``name`` (KeyError, naming those there are, if the law did not write it)."""
        for s in self.signals:
            if s.name == name:
                return s
        raise KeyError(f"no signal {name!r} (this run has: {', '.join(s.name for s in self.signals) or 'none'})")

    def dof_unit(self, name: str) -> tuple[str, str, str]:
        """(position, velocity, force) units of a DOF, by the robot's joint types."""
        return dof_units(name, joint_of(name, self.prismatic))

    @property
    def de(self) -> np.ndarray:
        return self.dq_d - self.dq

    @property
    def configuration_names(self) -> list[str]:
        """The coordinates of ``q`` and ``q_d``: the DOF names, a spatial base's rotation as its quaternion."""
        return configuration_names(self.dof_names, self.q.shape[1])

    def to_frame(self) -> pd.DataFrame:
        """The time series as a pandas DataFrame, one row per sampling instant, its columns named as in the
        stored ``timeseries.parquet``: ``t``, then ``q_d.<c>``, ``q.<c>``, ``dq_d.<d>``, ``dq.<d>``,
        ``F.<d>``, ``e.<d>``, then the law's signals ``sig.<name>.<d>`` (``sig.<name>``); ``attrs["spacectl"]``
        holds the DOF and coordinate names and every column's unit."""
        import pandas as pd

        columns = series_columns(self)
        frame = pd.DataFrame({name: values for name, (values, _unit) in columns.items()})
        frame.attrs["spacectl"] = {
            "dof_names": list(self.dof_names),
            "configuration_names": self.configuration_names,
            "units": {name: unit for name, (_values, unit) in columns.items()},
            "period": float(self.period),
            "substeps": int(self.substeps),
            "status": str(self.status),
            "diverged_at": self.diverged_at,
            **({"signals": [{"name": s.name, "unit": s.unit} for s in self.signals]} if self.signals else {}),
        }
        return frame


def series_columns(run: RunResult, every: int = 1) -> dict[str, tuple[np.ndarray, str]]:
    """The run's time series by column name (as stored, see :data:`SERIES`), each with its unit (s, m, rad,
    m/s, rad/s, N, N m, 1 for quaternion components); every ``every``-th sampling instant."""
    columns: dict[str, tuple[np.ndarray, str]] = {"t": (run.t[::every], "s")}
    coordinates = run.configuration_names
    for prefix, values in (("q_d", run.q_d), ("q", run.q)):
        for j, c in enumerate(coordinates):
            columns[f"{prefix}.{c}"] = (values[::every, j], coordinate_unit(c, joint_of(c, run.prismatic)))
    for prefix, values, unit in (("dq_d", run.dq_d, 1), ("dq", run.dq, 1), ("F", run.F, 2), ("e", run.e, 0)):
        for j, d in enumerate(run.dof_names):
            columns[f"{prefix}.{d}"] = (values[::every, j], run.dof_unit(d)[unit])
    if run.q_m is not None:
        for j, c in enumerate(coordinates):
            columns[f"q_m.{c}"] = (run.q_m[::every, j], coordinate_unit(c, joint_of(c, run.prismatic)))
    for prefix, values, unit in (("dq_m", run.dq_m, 1), ("F_cmd", run.F_cmd, 2)):
        for j, d in enumerate(run.dof_names if values is not None else ()):
            columns[f"{prefix}.{d}"] = (values[::every, j], run.dof_unit(d)[unit])
    for sig in run.signals:
        if not sig.per_dof:
            columns[f"{SIGNAL_PREFIX}{sig.name}"] = (sig.values[::every], signal_unit(sig.unit, None))
            continue
        for j, d in enumerate(run.dof_names):
            columns[f"{SIGNAL_PREFIX}{sig.name}.{d}"] = (
                sig.values[::every, j],
                signal_unit(sig.unit, d, run.prismatic),
            )
    return columns
