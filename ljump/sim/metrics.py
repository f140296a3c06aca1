"""Measurements on a :class:`~ljump.sim.mujoco_sim.SimResult`: flights, steps, tracking errors.

Everything here reads the recorded time series only (no MuJoCo), so it is cheap and testable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ljump.sim.mujoco_sim import SimResult

MIN_FLIGHT = 0.03  # [s] shorter airborne intervals are contact chatter, not flights


@dataclass(frozen=True)
class Flight:
    """An interval with neither foot on the ground.

    Attributes:
        liftoff_time, touchdown_time: [s].
        apex: highest CoM height during the flight [m].
    """

    liftoff_time: float
    touchdown_time: float
    apex: float

    @property
    def duration(self) -> float:
        return self.touchdown_time - self.liftoff_time


@dataclass(frozen=True)
class Step:
    """One contact interval of one foot: touchdown to liftoff (``None`` if still in contact)."""

    foot: str
    touchdown_time: float
    liftoff_time: float | None
    position: tuple[float, float, float]


def _intervals(flag: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [start, end) where ``flag`` is true."""
    f = np.r_[False, np.asarray(flag, dtype=bool), False].astype(int)
    d = np.diff(f)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def flights(result: SimResult, min_duration: float = MIN_FLIGHT) -> list[Flight]:
    """Airborne phases (both feet off the ground) longer than ``min_duration``."""
    air = ~result.touching["left"] & ~result.touching["right"]
    out = []
    for s, e in _intervals(air):
        if e >= len(result.t):  # still airborne at the end: not a completed flight
            continue
        if result.t[e] - result.t[s] < min_duration:
            continue
        out.append(Flight(float(result.t[s]), float(result.t[e]), float(result.com[s:e, 2].max())))
    return out


def steps(result: SimResult) -> list[Step]:
    """Contact intervals per foot, sorted by touchdown time; the position is the sole centre
    at mid-contact [m]. Brief chatter (< 30 ms) is merged into its neighbours by ignoring it."""
    out: list[Step] = []
    for foot, touching in result.touching.items():
        for s, e in _intervals(touching):
            if e < len(result.t) and result.t[e] - result.t[s] < MIN_FLIGHT:
                continue
            mid = (s + e - 1) // 2
            lo = float(result.t[e]) if e < len(result.t) else None
            out.append(Step(foot, float(result.t[s]), lo, tuple(float(x) for x in result.feet[foot][mid])))
    return sorted(out, key=lambda st: st.touchdown_time)


def tracking_errors(result: SimResult, t_from: float = 0.0) -> dict[str, float]:
    """CoM tracking errors after ``t_from`` [m]: RMS (3-D norm and per axis) and maximum."""
    sel = result.t >= t_from
    err = result.com[sel] - result.com_ref[sel]
    if len(err) == 0:  # nothing after t_from: report NaN (null in JSON), same keys
        nan = float("nan")
        return {"from_time": float(t_from), "com_rms": nan, "com_max": nan, "com_rms_x": nan, "com_rms_y": nan, "com_rms_z": nan}
    out = {
        "from_time": float(t_from),
        "com_rms": float(np.sqrt(np.mean(np.sum(err**2, axis=1)))),
        "com_max": float(np.max(np.linalg.norm(err, axis=1))),
    }
    for i, axis in enumerate("xyz"):
        out[f"com_rms_{axis}"] = float(np.sqrt(np.mean(err[:, i] ** 2)))
    return out


def summary(result: SimResult, *, tracking_from: float = 0.0, standing_height: float | None = None) -> dict[str, Any]:
    """The ``sim.json`` document of a scenario run (DESIGN §8 keys; jump-only keys are null)."""
    fl = flights(result)
    doc: dict[str, Any] = {
        "scenario": result.scenario,
        "fell": bool(result.fell),
        "fall_time": result.fall_time,
        "completed": bool(result.completed),
        "duration": float(result.sim_time),
        "measured_span": None,
        "template_span": None,
        "approach_speed": None,
        "final_speed": None,
        "steps": [
            {"foot": s.foot, "touchdown_time": s.touchdown_time, "liftoff_time": s.liftoff_time, "position": list(s.position)}
            for s in steps(result)
        ],
        "max_torque_ratio": result.max_torque_ratio,
        "realtime_factor": result.realtime_factor,
        "controller_tick_ms": result.tick_stats_ms(),
        "tracking": tracking_errors(result, tracking_from),
        "qp_failures": int(result.qp_failures),
        "non_foot_contacts": int(result.non_foot_contacts),
        "min_pelvis_height": float(np.min(result.pelvis_height)) if len(result.t) else None,
        "flights": [
            {"liftoff_time": f.liftoff_time, "touchdown_time": f.touchdown_time, "apex": f.apex} for f in fl
        ],
    }
    if standing_height is not None:
        doc["standing_com_height"] = float(standing_height)
        doc["apex_above_standing"] = [f.apex - standing_height for f in fl]
    return doc
