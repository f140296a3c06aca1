"""Run-up steering: which approach stance becomes the thrust, so that the thrust foot meets
the take-off board.

A long jumper counts strides to the board and adjusts the last ones. The humanoid's approach
is not repeatable enough to count on: released 0.3 m/s fast or slow, its sixth running foot
came down 0.93 m ahead of / 0.71 m behind the calibration run's (issue 8, the robustness
cases), so a fixed step count put the board out of the thrust re-solve's reach (IPOPT:
"violated: board by 0.58 / 0.41 m") and the re-solve without the board took off in front of
or over the pit's near edge. A step is 1.0-1.5 m, so choosing the stance, with either leg,
brings the board back within about half a step of the calibrated one; the re-solve at the
apex does the rest.

The decision for stance ``index`` is taken at the liftoff before it, from the apex the
current flight will reach (ballistic prediction): of this apex and the next one (a stride
further, as the mean apex-to-apex distance of the approach so far), the thrust comes after the
one whose distance to the board is nearer the calibration run's. Pure Python; units SI, world
frame, x forward.

A stride trim (off unless ``trim_gain`` > 0) steers the approach onto the calibration run's
apexes before that choice: at the liftoff before stance ``i`` (earlier than ``earliest``), with
the flight's apex ``d`` metres ahead of the calibration run's apex before the same stance, the
next flight aims ``trim_gain * d / n`` lower (a raise when behind), ``n`` being the flights
left before the earliest thrust; a lowering is capped at ``trim_cap``, a raise at
``trim_raise_cap`` (the same unless set: a toe-off stride answers a raise unreliably, below). A
lower flight is a shorter stride at the same speed. How far a stride answers its aim was
measured with examples/09 (steady runs, three flights aimed 3 cm off, six seeds;
docs/humanoid-jump.md, thirty-third session): on feet that roll onto their toes, aimed lower,
the touchdown after them came 10.2 m per metre of aim per flight sooner (median; 6.8 to 11.4),
but aimed higher a high flight was followed by a low one on three of six seeds (0.9; -11.8 to
6.3); on flat feet 3.7 (1.0 to 6.3) lower and 2.8 (1.2 to 3.7) higher, a weaker handle (the
flat stance does not deliver the push it is asked for). Behind the toe-off approach held 0.3 m/s
slow, the raises cost jumps: with ``trim_raise_cap`` 0, 10 of 32 jittered jumps completed
against 4, and held fast the same 20 (thirty-fourth session).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ljump.errors import ConfigError

#: the stride trim's default cap on an apex aim change [m] (RunUp and RunnerSettings share it)
STRIDE_TRIM_CAP = 0.03


@dataclass(frozen=True)
class RunUp:
    """Where the board is and which stances may be the thrust.

    Attributes:
        board_x: the take-off board (thrust foot centre) [m, world], from a calibration run.
        board_lead: board minus the CoM x of the calibration run's last apex [m].
        earliest: first stance index (0-based) that may be the thrust.
        latest: last one; the thrust comes there whatever the lead.
        apexes: the calibration run's apex x before each stance [m, world] (index 0, the
            release: NaN), for the stride trim.
        trim_gain: apex aim per metre of lead over the calibration run's apex, per flight
            left [m/m] (0: no trim); trim_cap: the largest lowering of an aim [m];
            trim_raise_cap: the largest raise [m] (None: ``trim_cap``; 0: the trim only lowers).
    """

    board_x: float
    board_lead: float
    earliest: int
    latest: int
    apexes: tuple[float, ...] = ()
    trim_gain: float = 0.0
    trim_cap: float = STRIDE_TRIM_CAP
    trim_raise_cap: float | None = None

    def __post_init__(self) -> None:
        if not 0 < self.earliest <= self.latest:
            raise ConfigError(
                f"earliest={self.earliest!r}, latest={self.latest!r} are not allowed: expected 0 < earliest <= latest"
            )
        check_stride_trim(self.trim_gain, self.trim_cap, self.trim_raise_cap)

    def apex_trim(self, index: int, apex_x: float) -> float:
        """The change of the apex aim [m] of stance ``index``'s liftoff, decided at the liftoff
        before it from that flight's apex at ``apex_x`` [m]: the stride trim (module docstring);
        0 without a trim, from the earliest thrust stance on, or where the calibration has no
        apex."""
        if self.trim_gain == 0.0 or index >= self.earliest or index >= len(self.apexes):
            return 0.0
        reference = self.apexes[index]
        if not math.isfinite(reference):
            return 0.0
        ahead = float(apex_x) - reference
        flights_left = self.earliest - index
        raise_cap = self.trim_cap if self.trim_raise_cap is None else self.trim_raise_cap
        return max(-self.trim_cap, min(raise_cap, -self.trim_gain * ahead / flights_left))

    def lead_error(self, apex_x: float) -> float:
        """Board ahead of the apex at ``apex_x`` [m] minus the calibration's lead [m]."""
        return (self.board_x - float(apex_x)) - self.board_lead

    def thrust_now(self, index: int, apex_x: float, stride: float) -> bool:
        """Whether stance ``index``, after the flight peaking at ``apex_x`` [m], is the thrust;
        ``stride`` [m]: how much further the next flight's apex would be."""
        if index < self.earliest:
            return False
        return index >= self.latest or self.lead_error(apex_x) <= 0.5 * float(stride)


def check_stride_trim(gain: float, cap: float, raise_cap: float | None = None) -> None:
    """A ConfigError naming the value and what is allowed unless ``gain`` [m/m] is in [0, 1],
    ``cap`` [m] in (0, 0.1] and ``raise_cap`` [m] None or in [0, 0.1]."""
    if isinstance(gain, bool) or not (isinstance(gain, (int, float)) and 0.0 <= gain <= 1.0):
        raise ConfigError(f"stride_trim_gain={gain!r} is not allowed: expected a number in [0, 1] m/m")
    if isinstance(cap, bool) or not (isinstance(cap, (int, float)) and 0.0 < cap <= 0.1):
        raise ConfigError(f"stride_trim_cap={cap!r} is not allowed: expected a height in (0, 0.1] m")
    if raise_cap is not None and (
        isinstance(raise_cap, bool) or not (isinstance(raise_cap, (int, float)) and 0.0 <= raise_cap <= 0.1)
    ):
        raise ConfigError(
            f"stride_trim_raise_cap={raise_cap!r} is not allowed: expected None (the lowering cap) or a height in [0, 0.1] m"
        )


__all__ = ["STRIDE_TRIM_CAP", "RunUp", "check_stride_trim"]
