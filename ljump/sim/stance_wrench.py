"""Where a stance's pitch comes from: per controller tick of one stance of a recorded run, the
ground force on the stance foot, where the CoM is over the foot, and the pitch moment about the
CoM that the QP planned against the one the body got, with the centre of pressure it implies.

Besides the ground only gravity acts on the robot, and gravity has no moment about the CoM, so
the measured change of the centroidal angular momentum is the moment of the ground's force
about the CoM. With one foot on flat ground at height ``z_g`` and a force ``F`` applied at the
centre of pressure ``p`` (free moment neglected), its pitch component is
``tau_y = (z_g - c_z) F_x - (p_x - c_x) F_z``, which gives ``p_x``. A thrust whose force
points behind the CoM pitches the body forward: the body leaves the ground spinning
(docs/humanoid-jump.md, seventeenth session). Reads the record only: no MuJoCo. Units SI,
world axes, x forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ljump.control.gait_spec import other
from ljump.control.step_planners import StepRecord
from ljump.errors import ConfigError
from ljump.sim.run_record import RunResult

#: [N] below this vertical force the centre of pressure is not computed (touchdown, liftoff)
MIN_COP_FORCE = 200.0


def implied_cop_x(com: np.ndarray, force: np.ndarray, pitch_moment: float, ground_z: float = 0.0) -> float:
    """x [m] of the centre of pressure of a ground force ``force`` [N] whose moment about the
    CoM ``com`` [m] has the pitch component ``pitch_moment`` [N m] (world y, positive pitches
    the body forward), on flat ground at ``ground_z`` [m]; NaN for a vertical force below
    :data:`MIN_COP_FORCE`."""
    c = np.asarray(com, float)
    f = np.asarray(force, float)
    if f[2] < MIN_COP_FORCE:
        return float("nan")
    return float(c[0] + ((ground_z - c[2]) * f[0] - float(pitch_moment)) / f[2])


@dataclass(frozen=True)
class StanceWrench:
    """One stance, tick by tick (N ticks, touchdown to liftoff).

    Attributes:
        label, leg: the step's label (``run``, ``thrust``, ``landing``) and stance leg.
        time: since touchdown [s], (N,).
        com_from_foot: CoM minus the stance sole site [m], (N, 3).
        force: ground force on the stance foot [N], (N, 3).
        other_force: ground force on the other foot [N], (N, 3): nonzero where it lands or
            drags before the stance ends (the centre of pressure then means nothing).
        planned_moment: pitch moment about the CoM the QP planned [N m], (N,); NaN where its QP
            failed (:attr:`RunResult.planned_angular_rate`).
        delivered_moment: the measured pitch momentum's change to the next tick per tick
            [N m], (N,); its sum times the tick is ``stance_angular_impulse``'s delivered.
        torso_pitch: forward pitch of the torso [rad], (N,).
        pitch_momentum: centroidal pitch momentum k_y [kg m²/s], (N,).
        tick: the controller tick [s].
    """

    label: str
    leg: str
    time: np.ndarray
    com_from_foot: np.ndarray
    force: np.ndarray
    other_force: np.ndarray
    planned_moment: np.ndarray
    delivered_moment: np.ndarray
    torso_pitch: np.ndarray
    pitch_momentum: np.ndarray
    tick: float

    def impulses(self) -> tuple[float, float]:
        """(planned, delivered) pitch impulse of the whole stance [kg m²/s] (NaN ticks as 0)."""
        return (float(np.nansum(self.planned_moment)) * self.tick, float(np.nansum(self.delivered_moment)) * self.tick)

    def windows(self, width: float) -> list[dict[str, float]]:
        """The stance in consecutive windows of ``width`` seconds: each window's start [s], the
        means of its CoM over the foot [m], its force and the other foot's vertical force [N],
        its planned and delivered moments [N m], the centre of pressure ahead of the sole site
        that the mean force and delivered moment imply [m] (means: a single tick's force is one
        physics step's and rings), the torso pitch [rad] and the pitch momentum at its start
        [kg m²/s]."""
        if not width > 0:
            raise ConfigError(f"width={width!r} is not allowed: expected a number > 0 s")
        per = max(int(round(width / self.tick)), 1)
        rows = []
        for start in range(0, len(self.time), per):
            sl = slice(start, min(start + per, len(self.time)))
            rel = self.com_from_foot[sl].mean(axis=0)
            f = self.force[sl].mean(axis=0)
            delivered = float(self.delivered_moment[sl].mean())
            # relative to the sole site, which lies on the ground: the ground is at z = 0
            cop = implied_cop_x(rel, f, delivered, ground_z=0.0)
            rows.append({
                "time": float(self.time[start]), "com_x": float(rel[0]), "com_z": float(rel[2]),
                "force_x": float(f[0]), "force_z": float(f[2]),
                "other_force_z": float(self.other_force[sl, 2].mean()),
                "planned_moment": float(np.nanmean(self.planned_moment[sl])) if np.isfinite(self.planned_moment[sl]).any() else float("nan"),
                "delivered_moment": delivered, "cop_ahead": cop,
                "torso_pitch": float(self.torso_pitch[sl].mean()), "pitch_momentum": float(self.pitch_momentum[start]),
            })
        return rows


#: [s] the foot plant: in its first 12 ms a jump stance of the Long Jump 3D-SLIP stops its
#: stance-leg mass m2 (the paper's passive force peak; docs/humanoid-jump.md, twenty-first session)
FOOT_PLANT_TIME = 0.012


@dataclass(frozen=True)
class FootPlant:
    """How a stance's CoM velocity changed in its first :data:`FOOT_PLANT_TIME` and in the rest
    of it, in the stance reference the controller tracked and in the robot [m/s, world x, y, z].

    Attributes:
        reference_plant, reference_rest: the reference's change over the foot plant and from
            its end to the liftoff (a jump stance's reference is its plan's, shifted by a
            constant velocity, so these are the plan's own changes).
        robot_plant, robot_rest: the measured CoM velocity's.
    """

    reference_plant: np.ndarray
    reference_rest: np.ndarray
    robot_plant: np.ndarray
    robot_rest: np.ndarray


def foot_plant(result: RunResult, step: StepRecord, window: float = FOOT_PLANT_TIME) -> FootPlant:
    """The velocity changes of ``step``'s stance over its first ``window`` [s] and the rest of
    it (see :class:`FootPlant`). The reference's velocity is the time derivative of the CoM
    reference the record holds (central differences over the ticks), up to the tick before the
    liftoff: at the liftoff tick the reference is the flight's."""
    if not (window > 0.0 and np.isfinite(window)):
        raise ConfigError(f"window={window!r} is not allowed: expected a number > 0 s")
    stance = result.stance_ticks(step)
    ticks = slice(stance.start, stance.stop - 1)
    t = result.sim.t[ticks]
    if len(t) < 3 or t[-1] - t[0] <= window:
        raise ConfigError(f"the {step.label} stance at {step.touchdown_time:.3f} s is not longer than window={window!r} s")
    v_ref = np.gradient(result.sim.com_ref[ticks], t, axis=0)
    v_robot = result.sim.com_vel[ticks]
    k = int(np.searchsorted(t, t[0] + window - 1e-9))
    return FootPlant(
        reference_plant=v_ref[k] - v_ref[0], reference_rest=v_ref[-1] - v_ref[k],
        robot_plant=v_robot[k] - v_robot[0], robot_rest=v_robot[-1] - v_robot[k],
    )


def stance_wrench(result: RunResult, step: StepRecord) -> StanceWrench:
    """The tick-by-tick record of ``step``'s stance (see :class:`StanceWrench`). The last tick
    of the record has no next one: its delivered moment is NaN."""
    ticks = result.stance_ticks(step)
    idx = np.arange(ticks.start, ticks.stop)
    dt = result.tick_period
    k = result.angular_momentum[:, 1]
    nxt = np.minimum(idx + 1, len(k) - 1)
    delivered = np.where(nxt > idx, (k[nxt] - k[idx]) / dt, np.nan)
    planned = (result.planned_angular_rate[idx, 1] if len(result.planned_angular_rate)
               else np.full(len(idx), np.nan))
    return StanceWrench(
        label=step.label, leg=step.leg,
        time=result.sim.t[idx] - step.touchdown_time,
        com_from_foot=result.sim.com[idx] - result.sim.feet[step.leg][idx],
        force=result.sim.grf[step.leg][idx],
        other_force=result.sim.grf[other(step.leg)][idx],
        planned_moment=np.asarray(planned, float),
        delivered_moment=delivered,
        torso_pitch=result.torso_pitch[idx] if len(result.torso_pitch) else np.full(len(idx), np.nan),
        pitch_momentum=k[idx],
        tick=dt,
    )


__all__ = ["FOOT_PLANT_TIME", "FootPlant", "MIN_COP_FORCE", "StanceWrench", "foot_plant", "implied_cop_x", "stance_wrench"]
