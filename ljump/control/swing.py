"""Swing-foot trajectories relative to the CoM (:class:`SwingTrajectory`): a Hermite curve in x/y
that swings the foot back before touchdown, a rise and a timed descent in z.

Pure NumPy (DESIGN §2 import rule). Units SI, world frame, x forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ljump.control.controller import FootTarget


def _min_jerk_s(s: float) -> tuple[float, float, float]:
    """Minimum-jerk profile 10s³-15s⁴+6s⁵ and its derivatives in s (clamped outside [0, 1])."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        10 * s**3 - 15 * s**4 + 6 * s**5,
        30 * s**2 - 60 * s**3 + 30 * s**4,
        60 * s - 180 * s**2 + 120 * s**3,
    )


def _hermite(s: float, p0: np.ndarray, m0: np.ndarray, p1: np.ndarray, m1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite curve in s in [0, 1] (tangents m0, m1 per unit s): value, d/ds, d²/ds²."""
    s2, s3 = s * s, s * s * s
    h = (2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2)
    dh = (6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s)
    ddh = (12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2)
    terms = (p0, m0, p1, m1)
    return (
        sum(c * x for c, x in zip(h, terms)),
        sum(c * x for c, x in zip(dh, terms)),
        sum(c * x for c, x in zip(ddh, terms)),
    )


@dataclass
class SwingTrajectory:
    """Swing-foot reference from liftoff to a (re-plannable) touchdown point.

    Horizontal (x, y): the foot moves *relative to the CoM* along a cubic Hermite curve from its
    anchor (relative position and velocity at ``t_anchor``) to ``end_rel`` with relative
    velocity ``end_rel_velocity`` at ``t_end`` (typically ``-retraction · v_com``: the leg swings
    back before touchdown, so the foot lands with a reduced ground speed). Planning relative to
    the CoM keeps the foot within the leg's reach: a world-frame minimum-jerk swing over 5 m at
    6 m/s would put the foot a metre ahead of the hip late in the swing. The world target is
    ``com(t) + rel(t)`` with the measured CoM. :meth:`retarget` re-anchors the curve at the
    current target, so a re-plan moves the target continuously (position and velocity).

    Vertical (z, world): ``min(rise(t - t_start), descent(t_end - t))``: the rise lifts the sole
    from ``start_z`` to ``apex_z`` (minimum jerk over ``rise_time``); the descent reaches the
    ground exactly at ``t_end`` with ``descent_speed`` downwards, decelerating at
    ``descent_deceleration`` (so it comes down faster earlier); past ``t_end`` it keeps going
    down to ``end_depth`` below the ground, so a late touchdown still comes. Only the time *to*
    touchdown enters the descent, so a re-planned touchdown time moves the descending target by
    its rate times the change (0.6-1.2 mm per ms in the last 0.1 s; the in-flight re-plans move
    it by 0.15 ms or less in 95% of the ticks of a traced run, 8 ms at most).

    Attributes:
        start_rel, start_rel_velocity: foot - CoM (x, y) [m] and its rate [m/s] at ``t_anchor``.
        start_z: sole height at ``t_start`` [m]; t_start: liftoff time [s].
        end_rel, end_rel_velocity: foot - CoM (x, y) at touchdown [m, m/s]; t_end: [s].
        ground: touchdown height [m]; apex_z: swing apex height [m] (<= start_z: no rise).
        rise_time: [s]; descent_speed: [m/s]; descent_deceleration: [m/s²]; end_depth: [m].
        pitch_start: toe-down sole pitch at liftoff [rad], blended to flat by the swing
            fraction ``pitch_until``: a flat foot far behind the hip would need more ankle
            dorsiflexion than the joint has.
        t_anchor: time of the horizontal anchor [s] (default ``t_start``).
    """

    start_rel: np.ndarray
    start_rel_velocity: np.ndarray
    start_z: float
    t_start: float
    end_rel: np.ndarray
    end_rel_velocity: np.ndarray
    t_end: float
    ground: float = 0.0
    apex_z: float = 0.3
    rise_time: float = 0.15
    descent_speed: float = 0.6
    descent_deceleration: float = 6.0
    end_depth: float = 0.03
    pitch_start: float = 0.0
    pitch_until: float = 0.5
    t_anchor: float | None = None

    def __post_init__(self) -> None:
        self.start_rel = np.asarray(self.start_rel, dtype=float)[:2].copy()
        self.start_rel_velocity = np.asarray(self.start_rel_velocity, dtype=float)[:2].copy()
        self.end_rel = np.asarray(self.end_rel, dtype=float)[:2].copy()
        self.end_rel_velocity = np.asarray(self.end_rel_velocity, dtype=float)[:2].copy()
        if self.t_anchor is None:
            self.t_anchor = self.t_start

    def _horizontal(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Relative (x, y) position, velocity, acceleration at ``t``."""
        t0 = float(self.t_anchor)  # type: ignore[arg-type]
        if t >= self.t_end:
            # Late touchdown: hold the planned foot - CoM offset while the velocity target keeps
            # asking for the retraction, a damping that swings the foot back as it comes down.
            # (Moving the target on with that velocity made runs fall sooner, 4/4 at ~1.1 s.)
            return self.end_rel.copy(), self.end_rel_velocity.copy(), np.zeros(2)
        dur = max(self.t_end - t0, 1e-3)
        s = float(np.clip((t - t0) / dur, 0.0, 1.0))
        r, dr, ddr = _hermite(s, self.start_rel, self.start_rel_velocity * dur, self.end_rel, self.end_rel_velocity * dur)
        return r, dr / dur, ddr / dur**2

    def _vertical(self, t: float) -> tuple[float, float, float]:
        """Sole height [m], rate [m/s], acceleration [m/s²] at ``t`` (see class docstring)."""
        tau = self.t_end - t
        v, a = self.descent_speed, self.descent_deceleration
        if tau >= 0.0:
            zd, vd, ad = self.ground + v * tau + 0.5 * a * tau * tau, -(v + a * tau), a
        else:
            zd = max(self.ground + v * tau, self.ground - self.end_depth)
            vd, ad = (-v if zd > self.ground - self.end_depth else 0.0), 0.0
        if self.apex_z > self.start_z:
            m, dm, ddm = _min_jerk_s((t - self.t_start) / self.rise_time)
            h = self.apex_z - self.start_z
            zr, vr, ar = self.start_z + h * m, h * dm / self.rise_time, h * ddm / self.rise_time**2
        else:
            zr, vr, ar = self.start_z, 0.0, 0.0
        return (zr, vr, ar) if zr < zd else (zd, vd, ad)

    def retarget(self, t: float, end_rel: np.ndarray, t_end: float, end_rel_velocity: np.ndarray | None = None) -> None:
        """Move the touchdown point (foot - CoM then) and time; the horizontal curve is
        re-anchored at its value at ``t`` so the target stays continuous."""
        rel, drel, _ = self._horizontal(t)
        self.start_rel, self.start_rel_velocity, self.t_anchor = rel, drel, float(t)
        self.end_rel = np.asarray(end_rel, dtype=float)[:2].copy()
        self.t_end = float(max(t_end, t + 0.01))
        if end_rel_velocity is not None:
            self.end_rel_velocity = np.asarray(end_rel_velocity, dtype=float)[:2].copy()

    def at(self, t: float, com: np.ndarray, com_velocity: np.ndarray, com_acceleration: np.ndarray | None = None) -> FootTarget:
        """Target sole pose/twist at ``t`` given the CoM state now (feet flat, facing +x)."""
        acc_c = np.zeros(3) if com_acceleration is None else np.asarray(com_acceleration, float)
        rel, drel, ddrel = self._horizontal(t)
        z, vz, az = self._vertical(t)
        # np.concatenate, not np.r_: the same arrays without np.r_'s parsing (its 25 000 calls
        # took 0.43 s of a profiled 5.0-s run of 2 s of steady running, most of them here)
        pos = np.concatenate((np.asarray(com, float)[:2] + rel, (z,)))
        vel = np.concatenate((np.asarray(com_velocity, float)[:2] + drel, (vz,)))
        acc = np.concatenate((acc_c[:2] + ddrel, (az,)))
        dur = max(self.t_end - self.t_start, 1e-3)
        s = (t - self.t_start) / dur
        pm, dpm, ddpm = _min_jerk_s(s / self.pitch_until)
        pitch = self.pitch_start * (1.0 - pm)
        inside = 0.0 < s < self.pitch_until
        w_y = -self.pitch_start * dpm / (self.pitch_until * dur) if inside else 0.0
        a_y = -self.pitch_start * ddpm / (self.pitch_until * dur) ** 2 if inside else 0.0
        c, sn = math.cos(pitch), math.sin(pitch)
        rot = np.array([[c, 0.0, sn], [0.0, 1.0, 0.0], [-sn, 0.0, c]])
        return FootTarget(pos, rot, np.concatenate((vel, (0.0, w_y, 0.0))), np.concatenate((acc, (0.0, a_y, 0.0))))
