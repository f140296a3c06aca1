"""Run-up steering (:mod:`ljump.control.runup`): which approach stance is the thrust."""

from __future__ import annotations

import pytest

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
