"""The sweep file: a base scenario, its controllers, grid axes and seeded random draws over field paths.

```yaml
name: payload_mc
scenario: ../paper/case_c.yaml          # relative to this file
controllers: [ctc, ctc_smc, tde_smc]    # default: every controller of the scenario
store: metrics                          # metrics (default): no time series; full: with them
timeseries_every: 10                    # store: full only: keep every 10th sampling instant
grid:                                   # each axis a list of values; several axes: their product
  controllers.tde_smc.period: [0.0005, 0.001, 0.002, 0.004]
samples: 200                            # draws per grid point
seed: 7
draws:                                  # uniform: [a, b], normal: [mu, sigma], loguniform: [a, b], choice: [...]
  plant.links.arm1.3.mass: {uniform: [10.0, 16.0]}
limits: {samples: 100000}               # the default: raise it here when a sweep means more
```

The number of samples (the grid's product times the draws per point) is checked against ``limits.samples``
here, from the lengths alone, before a sample is built.

Paths are those of :mod:`spacectl.scenario.overrides`. The shape is checked here; the paths and values against the
scenario when the sweep is expanded (:mod:`spacectl.run.expand`).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, model_validator

from ..files.names import NAME_PATTERN
from .robot import Finite, Strict

__all__ = ["DISTRIBUTIONS", "MAX_SAMPLES", "Distribution", "SweepFile", "SweepLimits"]

Pair = Annotated[list[Finite], Field(min_length=2, max_length=2)]
Name = Annotated[str, Field(pattern=NAME_PATTERN)]
DISTRIBUTIONS = ("uniform", "normal", "loguniform", "choice")


class Distribution(Strict):
    """One random axis: exactly one of ``uniform: [a, b]``, ``normal: [mu, sigma]``,
    ``loguniform: [a, b]`` (0 < a) or ``choice: [v1, v2, ...]`` (equally likely)."""

    uniform: Pair | None = None
    normal: Pair | None = None
    loguniform: Pair | None = None
    choice: Annotated[list[Any], Field(min_length=1)] | None = None

    @model_validator(mode="after")
    def _one(self) -> Distribution:
        given = [name for name in DISTRIBUTIONS if getattr(self, name) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one distribution: {', '.join(DISTRIBUTIONS)}")
        if self.uniform is not None and not self.uniform[0] <= self.uniform[1]:
            raise ValueError("uniform: [a, b] needs a <= b")
        if self.uniform is not None and not math.isfinite(self.uniform[1] - self.uniform[0]):
            raise ValueError("uniform: [a, b] needs a width b - a that is a finite number (this one overflows)")
        if self.normal is not None and self.normal[1] < 0.0:
            raise ValueError("normal: [mu, sigma] needs sigma >= 0")
        if self.loguniform is not None and not 0.0 < self.loguniform[0] <= self.loguniform[1]:
            raise ValueError("loguniform: [a, b] needs 0 < a <= b")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> list[Any]:
        """``n`` values, as plain Python numbers (or the choice's own values)."""
        if self.uniform is not None:
            return [float(x) for x in rng.uniform(*self.uniform, size=n)]
        if self.normal is not None:
            return [float(x) for x in rng.normal(*self.normal, size=n)]
        if self.loguniform is not None:
            low, high = (math.log(x) for x in self.loguniform)
            return [float(x) for x in np.exp(rng.uniform(low, high, size=n))]
        assert self.choice is not None
        return [self.choice[int(i)] for i in rng.integers(0, len(self.choice), size=n)]


MAX_SAMPLES = 100_000
"""The default of ``limits.samples``: a sweep's samples, each run once per controller."""


class SweepLimits(Strict):
    """What one sweep may hold at most, checked before its samples are built; raise a limit here when a
    sweep means it."""

    samples: Annotated[int, Field(ge=1)] = Field(
        default=MAX_SAMPLES, description="samples: the grid's points times the draws per point"
    )


class SweepFile(Strict):
    """A sweep file (see the module docstring)."""

    name: Name
    description: str = ""
    scenario: str = Field(description="the base scenario file, relative to the sweep file")
    controllers: Annotated[list[Name], Field(min_length=1)] | None = Field(
        default=None, description="the controllers to run (default: every one of the scenario)"
    )
    store: Literal["metrics", "full"] = Field(default="metrics", description="metrics: no time series")
    timeseries_every: Annotated[int, Field(ge=1)] | None = Field(
        default=None, description="store: full: keep every n-th sampling instant"
    )
    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] = Field(default_factory=dict)
    draws: dict[str, Distribution] = Field(default_factory=dict)
    samples: Annotated[int, Field(ge=1)] | None = Field(default=None, description="draws per grid point")
    seed: Annotated[int, Field(ge=0)] = 0
    limits: SweepLimits = Field(default_factory=SweepLimits)

    @property
    def sample_count(self) -> int:
        """The grid's points times the draws per point (1 without draws), from the lengths alone."""
        return math.prod(len(values) for values in self.grid.values()) * ((self.samples or 1) if self.draws else 1)

    def semantic_problems(self) -> list[tuple[tuple[str, ...], str]]:
        problems: list[tuple[tuple[str, ...], str]] = []
        if not self.grid and not self.draws:
            problems.append(((), "a sweep needs grid axes, draws or both"))
        if self.draws and self.samples is None:
            problems.append((("draws",), "random draws need samples: N"))
        if self.samples is not None and not self.draws:
            problems.append((("samples",), "samples: counts random draws, and there are none"))
        for path in set(self.grid) & set(self.draws):
            problems.append((("draws", path), "this path is a grid axis too"))
        if self.timeseries_every is not None and self.store != "full":
            problems.append((("timeseries_every",), "goes with store: full (store: metrics keeps no time series)"))
        problems.extend(self._limit_problems())
        first: dict[str, int] = {}
        for j, name in enumerate(self.controllers or []):
            if name in first:  # at the repeated item, not at the list
                problems.append((("controllers", j), f"{name!r} is listed twice (first as item {first[name]})"))
            first.setdefault(name, j)
        return problems

    def _limit_problems(self) -> list[tuple[tuple[str, ...], str]]:
        """The samples over ``limits.samples``, at the grid when its product alone is over, else at ``samples``."""
        limit, total = self.limits.samples, self.sample_count
        if total <= limit:
            return []
        points = math.prod(len(values) for values in self.grid.values())
        if points > limit or not self.draws:
            lengths = [str(len(values)) for values in self.grid.values()]
            shape = " x ".join(lengths if len(lengths) <= 8 else [*lengths[:8], "..."])
            where, message = ("grid",), f"the grid's {len(lengths)} axes ({shape}) make {_amount(points)} points"
        elif self.grid:
            where = ("samples",)
            message = f"{_amount(points)} grid points x {self.samples} draws make {_amount(total)} samples"
        else:
            where, message = ("samples",), f"{_amount(total)} samples"
        return [(where, f"{message}, over the limit {limit} (raise limits.samples in the sweep file if you mean it)")]


def _amount(n: int) -> str:
    """A count as written, or its order of magnitude when it is astronomical."""
    return str(n) if n < 10**15 else f"about 1e{int(math.log10(n))}"
