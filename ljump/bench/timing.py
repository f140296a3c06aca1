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
    """The wall time [s] and process CPU time [s] of every repeat and the value each repeat
    returned. On a shared machine the CPU time is the steadier number; the wall time is what
    a user waits."""

    times: tuple[float, ...]
    values: tuple[Any, ...] = field(repr=False)
    cpu_times: tuple[float, ...] = ()

    @property
    def stats(self) -> Stats:
        return Stats.of(self.times, "s")

    @property
    def cpu(self) -> Stats:
        return Stats.of(self.cpu_times, "s")

    @property
    def last(self) -> Any:
        return self.values[-1]


def repeat(fn: Callable[[], T], repeats: int) -> Sample:
    """Call ``fn`` ``repeats`` times; time each call with ``time.perf_counter`` [s]."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    times: list[float] = []
    cpu: list[float] = []
    values: list[T] = []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        values.append(fn())
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return Sample(tuple(times), tuple(values), tuple(cpu))


def timed(fn: Callable[[], T]) -> tuple[T, float]:
    """(fn(), wall time [s]) of one call."""
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start
