"""Run-up steering (:mod:`ljump.control.runup`): which approach stance is the thrust."""

from __future__ import annotations

import pytest

from ljump.control.running import RunnerSettings
from ljump.control.runup import RunUp
from ljump.errors import ConfigError

# the calibration run's last apex was 1.3 m before the board at x = 9.0
RUNUP = RunUp(board_x=9.0, board_lead=1.3, earliest=6, latest=8)


def test_the_lead_error_is_the_board_distance_beyond_the_calibrated_one() -> None:
    assert RUNUP.lead_error(7.7) == pytest.approx(0.0)
    assert RUNUP.lead_error(7.2) == pytest.approx(0.5)  # half a metre late
    assert RUNUP.lead_error(8.2) == pytest.approx(-0.5)  # half a metre early


@pytest.mark.parametrize(
    ("apex_x", "stride", "now"),
    [
        (7.7, 1.2, True),  # on the calibrated lead
        (7.15, 1.2, True),  # 0.55 m late: the next apex would be 0.65 m early
        (7.05, 1.2, False),  # 0.65 m late: the next apex, 0.55 m early, is nearer
        (7.05, 1.4, True),  # the same, with a longer stride: the next would be 0.75 m early
        (8.9, 1.2, True),  # early: waiting only makes it worse
    ],
)
def test_the_thrust_comes_after_the_apex_nearer_the_calibrated_lead(apex_x: float, stride: float, now: bool) -> None:
    assert RUNUP.thrust_now(7, apex_x, stride) is now


def test_the_thrust_never_comes_before_the_earliest_stance_and_always_at_the_latest() -> None:
    assert not RUNUP.thrust_now(5, 7.7, 1.2)  # on the lead, but too soon
    assert RUNUP.thrust_now(8, 5.0, 1.2)  # 2.7 m late, but the last allowed stance


@pytest.mark.parametrize(("earliest", "latest"), [(0, 4), (5, 4)])
def test_a_runup_window_must_be_a_nonempty_range_of_stances_after_the_first(earliest: int, latest: int) -> None:
    with pytest.raises(ConfigError, match="earliest"):
        RunUp(9.0, 1.3, earliest, latest)


# calibration apexes before stances 1-6 (index 0, the release: NaN), 1.2 m apart
APEXES = (float("nan"), 1.7, 2.9, 4.1, 5.3, 6.5, 7.7)
TRIMMED = RunUp(9.0, 1.3, 6, 8, APEXES, trim_gain=0.1, trim_cap=0.03)


def test_no_stride_trim_unless_a_gain_is_set() -> None:
    assert RunUp(9.0, 1.3, 6, 8, APEXES).apex_trim(3, 4.6) == 0.0


@pytest.mark.parametrize(
    ("index", "apex_x", "trim"),
    [
        (3, 4.1, 0.0),  # on the calibration's apex
        (3, 4.4, -0.1 * 0.3 / 3),  # 0.3 m ahead with three flights left (after stances 3, 4, 5): lower
        (5, 5.2, 0.1 * 0.3 / 1),  # 0.3 m behind with one flight left: higher
        (2, 4.9, -0.03),  # 2 m ahead: at the cap
        (6, 8.5, 0.0),  # from the earliest thrust stance on: the run-up's choice, not a trim
        (1, 1.0, 0.1 * 0.7 / 5),  # 0.7 m behind with five flights left
        (0, 5.0, 0.0),  # the release flight has no calibration apex (NaN)
    ],
)
def test_the_stride_trim_lowers_the_next_flight_of_a_run_ahead_of_its_calibration(index: int, apex_x: float,
                                                                                  trim: float) -> None:
    assert TRIMMED.apex_trim(index, apex_x) == pytest.approx(trim, abs=1e-12)


def test_a_stride_trim_beyond_the_calibrated_stances_is_none() -> None:
    short = RunUp(9.0, 1.3, 6, 8, APEXES[:4], trim_gain=0.1)
    assert short.apex_trim(4, 9.0) == 0.0


@pytest.mark.parametrize(("raise_cap", "index", "apex_x", "trim"), [
    (0.01, 5, 5.2, 0.01),  # 0.3 m behind, one flight left: 0.03 asked, the raise cap gives 0.01
    (0.0, 5, 5.2, 0.0),  # a raise cap of 0: the trim only lowers
    (0.0, 3, 4.4, -0.1 * 0.3 / 3),  # and a lowering is untouched by it
    (0.0, 2, 4.9, -0.03),  # nor its cap
    (None, 5, 5.2, 0.03),  # None: the lowering cap
])
def test_a_raise_cap_limits_the_raises_of_a_run_behind_its_calibration_and_not_the_lowerings(
        raise_cap: float | None, index: int, apex_x: float, trim: float) -> None:
    runup = RunUp(9.0, 1.3, 6, 8, APEXES, trim_gain=0.1, trim_cap=0.03, trim_raise_cap=raise_cap)
    assert runup.apex_trim(index, apex_x) == pytest.approx(trim, abs=1e-12)


@pytest.mark.parametrize(("gain", "cap", "raise_cap", "key"), [
    (-0.1, 0.03, None, "stride_trim_gain"), (2.0, 0.03, None, "stride_trim_gain"),
    (float("nan"), 0.03, None, "stride_trim_gain"), (True, 0.03, None, "stride_trim_gain"),
    (0.1, 0.0, None, "stride_trim_cap"), (0.1, 0.5, None, "stride_trim_cap"),
    (0.1, 0.03, -0.01, "stride_trim_raise_cap"), (0.1, 0.03, 0.2, "stride_trim_raise_cap"),
    (0.1, 0.03, float("nan"), "stride_trim_raise_cap"), (0.1, 0.03, False, "stride_trim_raise_cap"),
])
def test_a_bad_stride_trim_is_refused_by_name(gain: float, cap: float, raise_cap: float | None, key: str) -> None:
    with pytest.raises(ConfigError, match=f"{key}="):
        RunUp(9.0, 1.3, 6, 8, APEXES, trim_gain=gain, trim_cap=cap, trim_raise_cap=raise_cap)
    with pytest.raises(ConfigError, match=f"{key}="):
        RunnerSettings(stride_trim_gain=gain, stride_trim_cap=cap, stride_trim_raise_cap=raise_cap)
