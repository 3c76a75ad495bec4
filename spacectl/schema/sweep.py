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
```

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

__all__ = ["DISTRIBUTIONS", "Distribution", "SweepFile"]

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
            return [float(math.exp(x)) for x in rng.uniform(low, high, size=n)]
        assert self.choice is not None
        return [self.choice[int(i)] for i in rng.integers(0, len(self.choice), size=n)]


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
    samples: Annotated[int, Field(ge=1, le=1_000_000)] | None = Field(default=None, description="draws per grid point")
    seed: Annotated[int, Field(ge=0)] = 0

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
        if self.controllers is not None and len(set(self.controllers)) != len(self.controllers):
            problems.append((("controllers",), "lists a controller twice"))
        return problems
