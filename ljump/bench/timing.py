"""Repeat a measurement and summarize it: median, min and max of the repeats."""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Stats:
    """Median / min / max of ``n`` measurements in ``unit`` (e.g. 's', 'ms', 'cases/min')."""

    median: float
    min: float
    max: float
    n: int
    unit: str = "s"

    @classmethod
    def of(cls, values: Sequence[float], unit: str = "s") -> "Stats":
        """Stats of the finite ``values`` (all NaN when there are none)."""
        finite = [float(v) for v in values if math.isfinite(v)]
        if not finite:
            return cls(math.nan, math.nan, math.nan, 0, unit)
        return cls(statistics.median(finite), min(finite), max(finite), len(finite), unit)

    def scaled(self, factor: float, unit: str) -> "Stats":
        """The same stats times ``factor`` (e.g. 1e3 for s -> ms)."""
        return Stats(self.median * factor, self.min * factor, self.max * factor, self.n, unit)


@dataclass(frozen=True)
class Sample:
    """The wall time [s] of every repeat and the value each repeat returned."""

    times: tuple[float, ...]
    values: tuple[Any, ...] = field(repr=False)

    @property
    def stats(self) -> Stats:
        return Stats.of(self.times, "s")

    @property
    def last(self) -> Any:
        return self.values[-1]


def repeat(fn: Callable[[], T], repeats: int) -> Sample:
    """Call ``fn`` ``repeats`` times; time each call with ``time.perf_counter`` [s]."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    times: list[float] = []
    values: list[T] = []
    for _ in range(repeats):
        start = time.perf_counter()
        values.append(fn())
        times.append(time.perf_counter() - start)
    return Sample(tuple(times), tuple(values))


def timed(fn: Callable[[], T]) -> tuple[T, float]:
    """(fn(), wall time [s]) of one call."""
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start
