"""Statistics for batches of simulations: how sure a completion count is, and whether a change
moved it.

A run-jump-run is chaotic: a 0.4% stiffer contact or a different MuJoCo release moves single
runs from completed to fell. A batch of 32 jittered runs gives a rate, and two batches on the
same seeds give a paired comparison. Both need an error bar before a change is kept:

* :func:`wilson_interval`: the binomial confidence interval of a completion rate (Wilson's
  score interval; it stays inside [0, 1] and keeps its coverage at small n and rates near 0
  or 1, where the normal approximation does not).
* :func:`paired_comparison`: the seed-by-seed table of two batches and the exact McNemar
  test on the seeds whose outcome differs (the seeds both complete or both fail carry no
  information about the change).
* :func:`paired_shift`: the seed-by-seed shift of a per-run margin (a number every run has,
  such as the pitch momentum the jump's landing leaves with) and the sign test of its
  direction. An outcome is one bit that the state's last digits can flip; a margin that moves
  little under those digits shows how far a change moves the runs, which a count of 32
  outcomes cannot (whether that moves the outcomes is the count's to say;
  docs/humanoid-jump.md, twenty-third session).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from statistics import NormalDist, median

from ljump.errors import ConfigError


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval ``(low, high)`` of the rate ``successes / trials``.

    ``confidence`` is two-sided, in (0, 1). Raises :class:`ConfigError` unless
    ``0 <= successes <= trials`` and ``trials >= 1``.
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise ConfigError(f"successes={successes!r}, trials={trials!r} are not allowed: expected 0 <= successes <= trials, trials >= 1")
    if not 0.0 < confidence < 1.0:
        raise ConfigError(f"confidence={confidence!r} is not allowed: expected a number in (0, 1)")
    z = NormalDist().inv_cdf(0.5 + 0.5 * confidence)
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4 * trials * trials)) / denom
    # at 0 or n successes one end is exactly 0 or 1; rounding would leave it 1e-17 off
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value for ``only_a`` seeds that succeed under A alone and
    ``only_b`` under B alone: the binomial(only_a + only_b, 1/2) probability of a split at
    least as uneven. 1.0 when no seed differs."""
    if only_a < 0 or only_b < 0:
        raise ConfigError(f"only_a={only_a!r}, only_b={only_b!r} are not allowed: expected counts >= 0")
    n = only_a + only_b
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(only_a, only_b) + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


@dataclass(frozen=True)
class PairedComparison:
    """Seed-by-seed outcomes of batches A and B on their common seeds.

    Attributes:
        both, only_a, only_b, neither: counts of seeds that succeeded under both, A alone,
            B alone, neither.
        p_value: :func:`mcnemar_exact` of ``only_a`` and ``only_b``.
        missing: seeds in one batch only (left out of the counts).
    """

    both: int
    only_a: int
    only_b: int
    neither: int
    p_value: float
    missing: tuple[int, ...]

    @property
    def seeds(self) -> int:
        """Common seeds compared."""
        return self.both + self.only_a + self.only_b + self.neither


def paired_comparison(a: Mapping[int, bool], b: Mapping[int, bool]) -> PairedComparison:
    """Compare two batches given as seed -> succeeded."""
    common = sorted(set(a) & set(b))
    if not common:
        raise ConfigError("the two batches share no seed: expected runs on the same seeds (--first-seed, --jumps)")
    both = sum(a[s] and b[s] for s in common)
    only_a = sum(a[s] and not b[s] for s in common)
    only_b = sum(b[s] and not a[s] for s in common)
    neither = len(common) - both - only_a - only_b
    missing = tuple(sorted(set(a) ^ set(b)))
    return PairedComparison(both, only_a, only_b, neither, mcnemar_exact(only_a, only_b), missing)


@dataclass(frozen=True)
class PairedShift:
    """Seed-by-seed differences ``b[s] - a[s]`` of a per-run statistic.

    Attributes:
        seeds: common seeds that have the statistic in both batches.
        median: median of the differences (in the statistic's unit).
        higher, lower: seeds where B is above / below A (equal ones count in neither).
        p_value: exact two-sided sign test of ``higher`` against ``lower``
            (:func:`mcnemar_exact`).
        missing: seeds with the statistic in one batch only (left out).
    """

    seeds: int
    median: float
    higher: int
    lower: int
    p_value: float
    missing: tuple[int, ...]


def paired_shift(a: Mapping[int, float | None], b: Mapping[int, float | None]) -> PairedShift:
    """Compare a per-run statistic of two batches given as seed -> value (``None``: the run has
    none, e.g. it fell before the statistic is measured). Raises :class:`ConfigError` when no
    seed has a value in both."""
    have_a = {s for s, v in a.items() if v is not None}
    have_b = {s for s, v in b.items() if v is not None}
    common = sorted(have_a & have_b)
    if not common:
        raise ConfigError("the two batches share no seed with a value: expected runs on the same seeds that both measured it")
    diffs = [float(b[s]) - float(a[s]) for s in common]  # type: ignore[arg-type]
    higher = sum(d > 0.0 for d in diffs)
    lower = sum(d < 0.0 for d in diffs)
    missing = tuple(sorted(have_a ^ have_b))
    return PairedShift(len(common), median(diffs), higher, lower, mcnemar_exact(higher, lower), missing)
