"""Time meshes of a phase: the fraction of the (free) phase duration taken by each interval.

A phase with duration T and mesh fractions f_k has interval lengths h_k = T * f_k, so the mesh
stays valid while the optimizer changes T. Stiff starts (e.g. the foot-damper transient of the
Long Jump SLIP, rates 1e3-1e4 1/s in the first ~10 ms) want many short intervals early:
:meth:`Mesh.graded` and :meth:`Mesh.geometric` provide them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ljump.errors import ConfigError

_SUM_TOL = 1e-9


@dataclass(frozen=True)
class Mesh:
    """Interval fractions of a phase duration (positive, summing to 1)."""

    fractions: tuple[float, ...]

    def __post_init__(self) -> None:
        arr = np.asarray(self.fractions, dtype=float)
        if arr.ndim != 1 or arr.size < 1:
            raise ConfigError("mesh: need at least one interval")
        if np.any(~np.isfinite(arr)) or np.any(arr <= 0):
            raise ConfigError("mesh: every interval fraction must be positive and finite")
        if abs(arr.sum() - 1.0) > _SUM_TOL:
            raise ConfigError(f"mesh: fractions must sum to 1, got {arr.sum():.12g}")

    @property
    def intervals(self) -> int:
        return len(self.fractions)

    @property
    def array(self) -> NDArray[np.float64]:
        """The fractions as a numpy array."""
        return np.asarray(self.fractions, dtype=float)

    @property
    def breakpoints(self) -> NDArray[np.float64]:
        """Node positions as fractions of the duration: 0, f_0, f_0+f_1, ..., 1 (N+1 values)."""
        cum = np.concatenate([[0.0], np.cumsum(self.array)])
        cum[-1] = 1.0  # remove round-off so the last node is exactly at the phase end
        return cum

    @classmethod
    def from_fractions(cls, fractions: Sequence[float]) -> Mesh:
        """Normalize any positive weights to fractions summing to 1."""
        arr = np.asarray(fractions, dtype=float)
        if arr.ndim != 1 or arr.size < 1 or np.any(arr <= 0) or np.any(~np.isfinite(arr)):
            raise ConfigError("mesh: weights must be a non-empty list of positive numbers")
        return cls(tuple(float(v) for v in arr / arr.sum()))

    @classmethod
    def uniform(cls, intervals: int) -> Mesh:
        """``intervals`` equal intervals."""
        if intervals < 1:
            raise ConfigError(f"mesh: intervals must be >= 1, got {intervals}")
        return cls.from_fractions([1.0] * intervals)

    @classmethod
    def graded(
        cls, intervals: int, first_fraction: float = 0.05, first_intervals: int = 10
    ) -> Mesh:
        """``first_intervals`` equal intervals covering ``first_fraction`` of the duration, then
        ``intervals - first_intervals`` equal intervals for the rest."""
        if not 0.0 < first_fraction < 1.0:
            raise ConfigError(f"mesh: first_fraction must be in (0, 1), got {first_fraction}")
        if not 1 <= first_intervals < intervals:
            raise ConfigError(
                f"mesh: need 1 <= first_intervals < intervals, got {first_intervals} of {intervals}"
            )
        rest = intervals - first_intervals
        fine = [first_fraction / first_intervals] * first_intervals
        coarse = [(1.0 - first_fraction) / rest] * rest
        return cls.from_fractions(fine + coarse)

    @classmethod
    def geometric(cls, intervals: int, ratio: float = 1.2) -> Mesh:
        """Interval lengths growing by ``ratio`` from one interval to the next (ratio > 1 puts
        the short intervals at the start)."""
        if intervals < 1 or ratio <= 0:
            raise ConfigError("mesh: need intervals >= 1 and ratio > 0")
        return cls.from_fractions([ratio**k for k in range(intervals)])


def resolve_mesh(intervals: int, mesh: Mesh | Sequence[float] | None) -> Mesh:
    """The mesh a transcription uses: uniform over ``intervals`` unless ``mesh`` is given."""
    if mesh is None:
        return Mesh.uniform(intervals)
    if not isinstance(mesh, Mesh):
        mesh = Mesh.from_fractions(mesh)
    return mesh
