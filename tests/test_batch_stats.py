"""Batch statistics: the Wilson interval's reference values and coverage, the exact McNemar test,
the paired shift of a per-run margin."""

import math

import pytest

from ljump.errors import ConfigError
from ljump.sim.batch_stats import mcnemar_exact, paired_comparison, paired_shift, wilson_interval


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    # Wilson score intervals at 95%, Newcombe (1998), Stat. Med. 17:857, Table I (method 3)
    [(81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611), (1, 29, 0.0061, 0.1718)],
)
def test_wilson_interval_matches_reference_values(k: int, n: int, low: float, high: float) -> None:
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=1e-4) and hi == pytest.approx(high, abs=1e-4)


def test_wilson_interval_covers_the_rate_about_as_often_as_it_claims() -> None:
    """Exact coverage over the binomial distribution at n = 32 (a batch): near 95% for rates
    from 0.2 to 0.8 (Wilson's interval oscillates around its nominal level, never far below)."""
    n = 32
    intervals = [wilson_interval(k, n) for k in range(n + 1)]
    for p in (0.2, 0.35, 0.5, 0.6, 0.8):
        coverage = sum(math.comb(n, k) * p**k * (1 - p) ** (n - k) for k, (lo, hi) in enumerate(intervals) if lo <= p <= hi)
        assert 0.92 < coverage < 0.985, (p, coverage)


def test_wilson_interval_narrows_with_more_trials_and_rejects_bad_counts() -> None:
    lo32, hi32 = wilson_interval(19, 32)
    lo320, hi320 = wilson_interval(190, 320)
    assert lo32 < lo320 < 19 / 32 < hi320 < hi32
    for k, n in ((-1, 10), (11, 10), (0, 0)):
        with pytest.raises(ConfigError, match="successes="):
            wilson_interval(k, n)
    with pytest.raises(ConfigError, match="confidence=1"):
        wilson_interval(1, 2, confidence=1.0)


def test_mcnemar_exact_is_the_two_sided_binomial_sign_test() -> None:
    assert mcnemar_exact(0, 6) == pytest.approx(2 / 64)
    assert mcnemar_exact(9, 1) == pytest.approx(2 * (1 + 10) / 1024)
    assert mcnemar_exact(3, 3) == 1.0 and mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(2, 5) == mcnemar_exact(5, 2)
    with pytest.raises(ConfigError, match="only_a=-1"):
        mcnemar_exact(-1, 2)


def test_paired_comparison_counts_the_common_seeds_only() -> None:
    a = {0: True, 1: True, 2: False, 3: False, 4: True, 7: True}
    b = {0: True, 1: False, 2: True, 3: False, 4: False, 9: False}
    cmp = paired_comparison(a, b)
    assert (cmp.both, cmp.only_a, cmp.only_b, cmp.neither) == (1, 2, 1, 1)
    assert cmp.seeds == 5 and cmp.missing == (7, 9)
    assert cmp.p_value == pytest.approx(mcnemar_exact(2, 1))
    with pytest.raises(ConfigError, match="share no seed"):
        paired_comparison({0: True}, {1: True})


def test_paired_shift_is_the_median_difference_and_a_sign_test_on_seeds_with_both_values() -> None:
    a = {0: 10.0, 1: 12.0, 2: 8.0, 3: None, 4: 15.0, 5: 9.0, 6: 11.0}
    b = {0: 9.0, 1: 9.5, 2: 8.0, 3: 7.0, 4: 16.0, 5: 6.0, 7: 3.0}
    shift = paired_shift(a, b)
    # seeds 0, 1, 2, 4, 5: differences -1, -2.5, 0, +1, -3
    assert shift.seeds == 5 and shift.median == -1.0
    assert (shift.higher, shift.lower) == (1, 3) and shift.p_value == pytest.approx(mcnemar_exact(1, 3))
    assert shift.missing == (3, 6, 7)
    same = paired_shift(a, a)
    assert same.median == 0.0 and (same.higher, same.lower, same.p_value) == (0, 0, 1.0)
    with pytest.raises(ConfigError, match="share no seed with a value"):
        paired_shift({0: None, 1: 2.0}, {0: 1.0, 2: 2.0})
