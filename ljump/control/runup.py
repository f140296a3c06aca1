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
"""

from __future__ import annotations

from dataclasses import dataclass

from ljump.errors import ConfigError


@dataclass(frozen=True)
class RunUp:
    """Where the board is and which stances may be the thrust.

    Attributes:
        board_x: the take-off board (thrust foot centre) [m, world], from a calibration run.
        board_lead: board minus the CoM x of the calibration run's last apex [m].
        earliest: first stance index (0-based) that may be the thrust.
        latest: last one; the thrust comes there whatever the lead.
    """

    board_x: float
    board_lead: float
    earliest: int
    latest: int

    def __post_init__(self) -> None:
        if not 0 < self.earliest <= self.latest:
            raise ConfigError(
                f"earliest={self.earliest!r}, latest={self.latest!r} are not allowed: expected 0 < earliest <= latest"
            )

    def lead_error(self, apex_x: float) -> float:
        """Board ahead of the apex at ``apex_x`` [m] minus the calibration's lead [m]."""
        return (self.board_x - float(apex_x)) - self.board_lead

    def thrust_now(self, index: int, apex_x: float, stride: float) -> bool:
        """Whether stance ``index``, after the flight peaking at ``apex_x`` [m], is the thrust;
        ``stride`` [m]: how much further the next flight's apex would be."""
        if index < self.earliest:
            return False
        return index >= self.latest or self.lead_error(apex_x) <= 0.5 * float(stride)


__all__ = ["RunUp"]
