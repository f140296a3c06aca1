"""Free choices of the steady-state 3D-SLIP running gait (:func:`ljump.gait.solve_gait`).

A periodic two-step 3D-SLIP gait at a given forward speed has, after the periodicity
conditions, four free choices. ljump fixes them as *physical* quantities that stay the same
across speeds (human leg stiffness is roughly speed independent, Farley & McMahon), so one
:class:`GaitSettings` gives a gait for every speed from 3 to 8 m/s:

* ``tof_height``  -- CoM height at top of flight (TOF);
* ``l_td``        -- touchdown leg length of eq. (12), hip to foot;
* ``k_s``         -- leg stiffness;
* ``step_width``  -- lateral distance between successive footprints.

The solver then finds the touchdown angles theta, phi, the TOF lateral velocity and the
lateral TOF position about the gait's mid-line. Periodic gaits fold: for a given ``l_td`` and
``k_s`` they exist only above a minimum ``tof_height`` (about 0.93 m at 3 m/s with the
defaults); below it :func:`solve_gait` raises ``InfeasibleError``.

Field ``metadata`` carries ``unit``/``min``/``max``/``choices``/``doc`` in the same shape as
``ljump.config`` uses, so the YAML ``gait:`` section is validated from here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

from ljump.errors import ConfigError

STANCE_LEGS: tuple[str, ...] = ("right", "left")


def _param(default: Any, unit: str = "", *, min: float | None = None,
           max: float | None = None, choices: tuple[Any, ...] | None = None,
           doc: str = "") -> Any:
    """Dataclass field with validation metadata (bounds inclusive)."""
    return field(default=default,
                 metadata={"unit": unit, "min": min, "max": max, "choices": choices, "doc": doc})


@dataclass(frozen=True)
class GaitSettings:
    """Every free choice of the steady-state running gait, with units and allowed ranges."""

    tof_height: float = _param(
        0.98, "m", min=0.5, max=1.6,
        doc="CoM height at top of flight; must lie above the fold (~0.93 m at 3 m/s)")
    l_td: float = _param(
        0.97, "m", min=0.7, max=0.97,
        doc="touchdown leg length of eq (12), hip to foot (Table III bounds)")
    k_s: float = _param(
        20e3, "N/m", min=10e3, max=100e3,
        doc="3D-SLIP leg stiffness, the same at every speed (Table III bounds)")
    hip_lateral_offset: float = _param(
        0.09, "m", min=0.0, max=0.3,
        doc="w in p_hip = [0, +-w, 0]: lateral hip offset of the humanoid, CoM at hip height")
    step_width: float = _param(
        0.05, "m", min=0.0, max=0.5,
        doc="lateral distance between the right and the left footprints")
    stance_leg: str = _param(
        "right", choices=STANCE_LEGS,
        doc="leg of the stance that follows the reported TOF (the thrust leg)")
    intervals: int = _param(
        30, "", min=4, max=400, doc="RK4 shooting intervals over the stance")
    substeps: int = _param(
        4, "", min=1, max=50, doc="RK4 substeps per shooting interval")
    periodicity_tol: float = _param(
        1e-9, "", min=1e-13, max=1e-3,
        doc="max |mirrored next TOF - TOF| [m, m/s] of the adaptive re-simulation")
    polish: bool = _param(
        True, doc="Newton-polish the NLP solution on the adaptive (DOP853) step map")

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            meta = f.metadata
            key = f"gait.{f.name}"
            if meta.get("choices") is not None:
                if value not in meta["choices"]:
                    allowed = ", ".join(str(c) for c in meta["choices"])
                    raise ConfigError(f"{key} = {value!r}: allowed {allowed}")
                continue
            if isinstance(value, bool) or meta.get("min") is None:
                continue
            lo, hi, unit = meta["min"], meta["max"], meta.get("unit", "")
            if not (isinstance(value, (int, float)) and lo <= value <= hi):
                raise ConfigError(f"{key} = {value!r}: allowed {lo} <= {f.name} <= {hi} {unit}"
                                  .rstrip())
            if f.type in ("int", int) and not isinstance(value, int):
                raise ConfigError(f"{key} = {value!r}: must be an integer")

    def p_hip(self, leg: str | None = None) -> tuple[float, float, float]:
        """CoM-to-hip vector [m] of eq (12) for ``leg`` (default ``stance_leg``)."""
        side = self.stance_leg if leg is None else leg
        if side not in STANCE_LEGS:
            raise ConfigError(f"leg = {side!r}: allowed {', '.join(STANCE_LEGS)}")
        w = self.hip_lateral_offset
        return (0.0, w if side == "left" else -w, 0.0)
