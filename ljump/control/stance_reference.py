"""Stance CoM references: sampled trajectories, the 3D-SLIP stance simulated from the measured
touchdown (:class:`SlipStanceReference`, re-planned every 10 ms and energy-matched), and the
half-sine push that aims a flight's apex.

Pure NumPy (DESIGN §2 import rule). Units SI, world frame, x forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ljump.control.gait_spec import GRAVITY
from ljump.errors import ConfigError


class StanceReference(Protocol):
    """A CoM trajectory for one stance, on the clock of its touchdown (t = 0 at touchdown)."""

    duration: float

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM position, velocity, acceleration [m, m/s, m/s²] at ``t`` after touchdown."""
        ...


@dataclass(frozen=True, eq=False)
class SampledStance:
    """A stance CoM trajectory sampled on ``t`` (from 0 at touchdown to ``duration``).

    Attributes:
        t: times [s], shape (n,), increasing from 0.
        position, velocity, acceleration: CoM samples (n, 3) [m, m/s, m/s²].
        foot: stance foot position [m].
        label: what produced it (e.g. ``"slip"``, ``"thrust"``).
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    foot: np.ndarray
    label: str = "slip"

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    @property
    def liftoff_position(self) -> np.ndarray:
        return self.position[-1].copy()

    @property
    def liftoff_velocity(self) -> np.ndarray:
        return self.velocity[-1].copy()

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tc = float(np.clip(t, 0.0, self.duration))
        if t > self.duration:  # past liftoff: continue ballistically
            dt = t - self.duration
            p0, v0 = self.position[-1], self.velocity[-1]
            grav = np.array([0.0, 0.0, -GRAVITY])
            return p0 + v0 * dt + 0.5 * grav * dt * dt, v0 + grav * dt, grav
        i = int(np.clip(np.searchsorted(self.t, tc) - 1, 0, len(self.t) - 2))
        span = self.t[i + 1] - self.t[i]
        w = (tc - self.t[i]) / span if span > 0 else 0.0

        def lerp(a: np.ndarray) -> np.ndarray:
            return (1.0 - w) * a[i] + w * a[i + 1]

        return lerp(self.position), lerp(self.velocity), lerp(self.acceleration)


def _smoothstep(s: float) -> tuple[float, float, float]:
    """Cubic 3s²-2s³ on [0, 1] and its first two derivatives in s (clamped outside)."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return 3 * s * s - 2 * s**3, 6 * s - 6 * s * s, 6 - 12 * s


def apex_correction(liftoff_z: float, liftoff_vz: float, apex_height: float, g: float = GRAVITY) -> float:
    """Vertical velocity [m/s] to add at a liftoff at ``liftoff_z`` [m] with ``liftoff_vz``
    [m/s] so that the flight peaks at ``apex_height`` [m] (a zero rise if the liftoff is
    already above it).

    A :func:`half_sine_push` that adds it over a stance of T seconds also raises the liftoff by
    ``d T/2`` (1-2 cm here), so the flight peaks that much higher. Aiming exactly (solving for
    that too) asks for less push, and the robot, which delivers less than its reference late in
    stance, then fell in 4 of 4 run-jump-runs that completed 5 of 6 times with this one.
    """
    return math.sqrt(2.0 * g * max(float(apex_height) - float(liftoff_z), 0.0)) - float(liftoff_vz)


def half_sine_push(elapsed: float, duration: float, dvz: float) -> tuple[float, float, float]:
    """Height, vertical velocity and acceleration [m, m/s, m/s²] added ``elapsed`` seconds
    into a half-sine of vertical acceleration ``dvz · π/(2 T) sin(π s)`` over ``duration`` T
    (it adds ``dvz`` of vertical velocity; after T it is carried on at that velocity).

    Peaking at mid-stance, where the leg is near vertical, it adds little pitching moment.
    """
    if dvz == 0.0 or elapsed <= 0.0 or duration <= 0.0:
        return 0.0, 0.0, 0.0
    u = min(elapsed, duration)
    amp = dvz * math.pi / (2.0 * duration)
    w = math.pi / duration
    dz = amp / w * u - amp / w**2 * math.sin(w * u) + dvz * max(elapsed - duration, 0.0)
    return dz, amp / w * (1.0 - math.cos(w * u)), (amp * math.sin(w * u) if elapsed < duration else 0.0)


def aimed_at_apex(stance: SampledStance, apex_height: float, g: float = GRAVITY) -> SampledStance:
    """``stance`` with the :func:`half_sine_push` over its whole duration that gives the liftoff
    the vertical velocity of a flight to ``apex_height`` [m] (same point as ``stance.position``;
    see :func:`apex_correction`)."""
    duration = stance.duration - float(stance.t[0])
    dvz = apex_correction(stance.liftoff_position[2], stance.liftoff_velocity[2], apex_height, g)
    add = np.array([half_sine_push(float(t) - float(stance.t[0]), duration, dvz) for t in stance.t])
    pos, vel, acc = stance.position.copy(), stance.velocity.copy(), stance.acceleration.copy()
    pos[:, 2] += add[:, 0]
    vel[:, 2] += add[:, 1]
    acc[:, 2] += add[:, 2]
    return SampledStance(stance.t.copy(), pos, vel, acc, stance.foot.copy(), stance.label)


def slip_stance(
    com: np.ndarray,
    com_velocity: np.ndarray,
    foot: np.ndarray,
    k_s: float,
    mass: float,
    *,
    rest_length: float | None = None,
    extension: float = 0.0,
    extension_time: float = 0.15,
    t0: float = 0.0,
    g: float = GRAVITY,
    dt: float = 5e-4,
    max_time: float = 0.6,
) -> SampledStance:
    """3D-SLIP stance from a touchdown state, integrated with RK4 until the spring is at rest.

    Dynamics: ``m p̈ = k_s (r0(t) - |p - f|) (p - f)/|p - f| + m g``. The rest length is
    ``r0(t) = rest_length + extension * smoothstep(t / extension_time)`` (a smooth leg push that
    adds ``≈ k_s ∫ ext d(compression)`` of work; ``extension = 0`` is the plain SLIP).

    Args:
        com, com_velocity: CoM at touchdown [m, m/s].
        foot: stance foot (anchor) [m].
        k_s: leg stiffness [N/m]; mass: [kg].
        rest_length: r0 at touchdown [m] (default: the touchdown distance |com - foot|).
        extension, extension_time: rest-length push [m] and its ramp time [s].
        t0: stance time at ``com`` [s] (> 0 when re-planning mid-stance: the rest-length
            schedule keeps its touchdown clock; the returned samples are still on the stance
            clock, starting at ``t0``).
        dt: RK4 step [s]; max_time: give up after this long [s].

    Returns:
        The sampled stance up to liftoff (spring force back to zero while the leg lengthens).

    Raises:
        ConfigError: no liftoff within ``max_time`` (e.g. the CoM falls through the leg).
    """
    # Scalar floats, not 3-vectors: the stance is re-planned every few controller ticks (up to
    # eight integrations per re-plan, energy_matched_stance), and numpy's per-call overhead on
    # 3-vectors made it a quarter of a profiled steady run. Every operation is the one the
    # vector form did, in its order (numpy's norm and dot of a 3-vector equalled the plain sums
    # on 200 000 random vectors here), so the samples are the same to the bit
    # (tests/test_running.py).
    foot = np.asarray(foot, dtype=float)
    fx, fy, fz = (float(c) for c in foot)
    px, py, pz = (float(c) for c in np.asarray(com, dtype=float))
    px, py, pz = px - fx, py - fy, pz - fz
    vx, vy, vz = (float(c) for c in np.asarray(com_velocity, dtype=float))
    r0 = math.sqrt(px * px + py * py + pz * pz) if rest_length is None else float(rest_length)
    k_s, mass, g, dt = float(k_s), float(mass), float(g), float(dt)
    half, sixth = 0.5 * dt, dt / 6.0

    def rest_at(t: float) -> float:
        return r0 + extension * _smoothstep(t / extension_time)[0]

    def acc(t: float, x: float, y: float, z: float) -> tuple[float, float, float]:
        r = math.sqrt(x * x + y * y + z * z)
        c = max(k_s * (rest_at(t) - r), 0.0) / mass
        return c * x / r + 0.0, c * y / r + 0.0, c * z / r - g

    t = float(t0)
    a = acc(t, px, py, pz)
    ts, ps, vs, as_ = [t], [(px, py, pz)], [(vx, vy, vz)], [a]
    for _ in range(int(max_time / dt)):
        (k1ax, k1ay, k1az) = a
        k2vx, k2vy, k2vz = vx + half * k1ax, vy + half * k1ay, vz + half * k1az
        k2ax, k2ay, k2az = acc(t + half, px + half * vx, py + half * vy, pz + half * vz)
        k3vx, k3vy, k3vz = vx + half * k2ax, vy + half * k2ay, vz + half * k2az
        k3ax, k3ay, k3az = acc(t + half, px + half * k2vx, py + half * k2vy, pz + half * k2vz)
        k4vx, k4vy, k4vz = vx + dt * k3ax, vy + dt * k3ay, vz + dt * k3az
        k4ax, k4ay, k4az = acc(t + dt, px + dt * k3vx, py + dt * k3vy, pz + dt * k3vz)
        nx = px + sixth * (vx + 2 * k2vx + 2 * k3vx + k4vx)
        ny = py + sixth * (vy + 2 * k2vy + 2 * k3vy + k4vy)
        nz = pz + sixth * (vz + 2 * k2vz + 2 * k3vz + k4vz)
        nvx = vx + sixth * (k1ax + 2 * k2ax + 2 * k3ax + k4ax)
        nvy = vy + sixth * (k1ay + 2 * k2ay + 2 * k3ay + k4ay)
        nvz = vz + sixth * (k1az + 2 * k2az + 2 * k3az + k4az)
        t_new = t + dt
        rest = rest_at(t_new)
        r_new = math.sqrt(nx * nx + ny * ny + nz * nz)
        if t_new > 0.02 and r_new >= rest and nx * nvx + ny * nvy + nz * nvz > 0.0 and r_new > 0.0:
            # Liftoff between t and t_new: interpolate to the crossing of r = rest.
            d_old = math.sqrt(px * px + py * py + pz * pz) - rest_at(t)
            d_new = r_new - rest
            w = min(max(-d_old / (d_new - d_old), 0.0), 1.0) if d_new != d_old else 1.0
            u = 1 - w
            ts.append(t + w * dt)
            ps.append((u * px + w * nx, u * py + w * ny, u * pz + w * nz))
            vs.append((u * vx + w * nvx, u * vy + w * nvy, u * vz + w * nvz))
            as_.append((0.0, 0.0, -g))
            break
        if nz <= 0.0:
            raise ConfigError("SLIP stance: the CoM fell to the foot height before liftoff")
        px, py, pz, vx, vy, vz, t = nx, ny, nz, nvx, nvy, nvz, t_new
        a = acc(t, px, py, pz)
        ts.append(t)
        ps.append((px, py, pz))
        vs.append((vx, vy, vz))
        as_.append(a)
    else:
        raise ConfigError(f"SLIP stance: no liftoff within {max_time:g} s")
    pos = np.array(ps) + foot[None, :]
    return SampledStance(np.array(ts), pos, np.array(vs), np.array(as_), foot.copy(), "slip")


def energy_matched_stance(
    com: np.ndarray,
    com_velocity: np.ndarray,
    foot: np.ndarray,
    k_s: float,
    mass: float,
    target_energy: float,
    *,
    max_extension: float = 0.06,
    extension_time: float = 0.12,
    rest_length: float | None = None,
    t0: float = 0.0,
    g: float = GRAVITY,
    dt: float = 5e-4,
) -> tuple[SampledStance, float]:
    """A SLIP stance whose liftoff energy per mass is ``target_energy`` [J/kg] (if reachable),
    and its rest-length push [m].

    The rest-length push ``extension`` in [-max_extension, max_extension] [m] is found by the
    secant method on the liftoff energy (monotone in the push). Clamped at the bounds when the
    target is out of reach.
    """

    def run(ext: float) -> tuple[SampledStance, float]:
        st = slip_stance(
            com, com_velocity, foot, k_s, mass, rest_length=rest_length, extension=ext,
            extension_time=extension_time, t0=t0, g=g, dt=dt,
        )
        v = st.liftoff_velocity
        e = 0.5 * float(v @ v) + g * float(st.liftoff_position[2])
        return st, e - target_energy

    x0, (s0, f0) = 0.0, run(0.0)
    if abs(f0) < 1e-3:
        return s0, 0.0
    x1 = float(np.clip(-f0 / (k_s / mass * 0.05), -max_extension, max_extension))
    s1, f1 = run(x1)
    best = min(((abs(f0), s0, x0), (abs(f1), s1, x1)), key=lambda a: a[0])
    for _ in range(6):
        if abs(f1) < 1e-3 or f1 == f0:
            break
        x2 = float(np.clip(x1 - f1 * (x1 - x0) / (f1 - f0), -max_extension, max_extension))
        if x2 == x1:
            break
        x0, f0 = x1, f1
        x1 = x2
        s1, f1 = run(x1)
        if abs(f1) < best[0]:
            best = (abs(f1), s1, x1)
    return best[1], best[2]


@dataclass
class SlipStanceReference:
    """A 3D-SLIP stance reference that is re-planned from the measured state during stance.

    At touchdown the SLIP is simulated from the measured CoM state about the measured foot,
    with the rest-length push that matches ``target_energy``. The foot plant of a real leg is
    an impact the point-mass template does not have: it changes the CoM velocity within a few
    milliseconds, and a fixed reference would then ask for forces far off the leg axis (a
    forward push with the foot ahead of the body) that the joints cannot produce. So every
    ``replan_period`` the SLIP is re-simulated from the measured state on the same rest-length
    schedule (the push is re-solved for the energy at the first re-plans, ``resolve_until``), and
    the CoM task tracks that: it then mostly feeds forward the spring force along the leg.

    Attributes:
        foot: stance foot [m]; k_s: [N/m]; mass: [kg]; target_energy: [J/kg].
        rest_length: spring rest length at touchdown [m]; extension: current push [m].
        replan_period: [s]; resolve_until: re-solve the push up to this stance time [s].
    """

    foot: np.ndarray
    k_s: float
    mass: float
    target_energy: float
    rest_length: float
    extension: float
    trajectory: SampledStance
    replan_period: float = 0.01
    resolve_until: float = 0.06
    extension_time: float = 0.12
    g: float = GRAVITY
    label: str = "slip"
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    apex_height: float | None = None
    _last_replan: float = 0.0
    _bump: tuple[float, float, float] = (0.0, 0.0, 0.0)  # (start [s], duration [s], dvz [m/s])

    @classmethod
    def at_touchdown(
        cls, com: np.ndarray, com_velocity: np.ndarray, foot: np.ndarray, k_s: float, mass: float,
        target_energy: float, *, g: float = GRAVITY, offset: np.ndarray | None = None, **kwargs: float,
    ) -> SlipStanceReference:
        """The reference of a stance that starts now (stance clock 0) from the measured state.

        ``offset``: robot CoM minus template point [m] (:attr:`GaitSpec.com_offset`);
        ``target_energy`` is that of the template point.
        """
        off = np.zeros(3) if offset is None else np.asarray(offset, float)
        foot = np.asarray(foot, float).copy()
        p = np.asarray(com, float) - off
        r0 = float(np.linalg.norm(p - foot))
        traj, ext = energy_matched_stance(p, com_velocity, foot, k_s, mass, target_energy, rest_length=r0, g=g)
        ref = cls(foot, k_s, mass, target_energy, r0, ext, traj, g=g, offset=off, **kwargs)  # type: ignore[arg-type]
        ref._aim_apex(0.0)
        return ref

    def _aim_apex(self, t: float) -> None:
        """Plan the vertical correction (:func:`half_sine_push` over the remaining stance) that
        makes the flight after liftoff peak at :attr:`apex_height` (template point, world z) [m].

        The SLIP from a perturbed touchdown lifts off with the right energy but the wrong split
        between forward and vertical speed: flights then vary from 0.05 to 0.35 s and a short
        one leaves the swing foot no time to come down.
        """
        if self.apex_height is None:
            return
        remaining = self.trajectory.duration - t
        if remaining <= 1e-3:
            return
        p_lo, v_lo = self.trajectory.liftoff_position, self.trajectory.liftoff_velocity
        self._bump = (t, remaining, apex_correction(p_lo[2], v_lo[2], self.apex_height, self.g))

    @property
    def duration(self) -> float:
        return self.trajectory.duration

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, v, a = self.trajectory.at(t)
        t0, dur, dvz = self._bump
        dz, dv, da = half_sine_push(t - t0, dur, dvz)
        return p + self.offset + np.array([0.0, 0.0, dz]), v + np.array([0.0, 0.0, dv]), a + np.array([0.0, 0.0, da])

    def update(self, t: float, com: np.ndarray, com_velocity: np.ndarray) -> None:
        """Re-plan from the measured state at stance time ``t`` if a period has passed."""
        if t - self._last_replan < self.replan_period or t >= self.duration:
            return
        self._last_replan = t
        com = np.asarray(com, float) - self.offset
        try:
            if t <= self.resolve_until:
                self.trajectory, self.extension = energy_matched_stance(
                    com, com_velocity, self.foot, self.k_s, self.mass, self.target_energy,
                    rest_length=self.rest_length, t0=t, g=self.g, extension_time=self.extension_time,
                )
            else:
                self.trajectory = slip_stance(
                    com, com_velocity, self.foot, self.k_s, self.mass, rest_length=self.rest_length,
                    extension=self.extension, extension_time=self.extension_time, t0=t, g=self.g,
                )
            self._aim_apex(t)
        except ConfigError:
            pass  # no liftoff from this state (e.g. the CoM sank): keep the previous plan


@dataclass(eq=False)
class ProgressIndexedStance:
    """``base`` replayed by the CoM's forward progress over the foot instead of by the clock.

    A jump stance's reference is the template's, sampled on the template's clock. The robot
    does not execute the template's foot plant (its 14.5 kg stance leg stopped in ~10 ms) and
    runs 0.5-0.8 m/s faster than the reference through the thrust and the landing, so by the
    clock it is ever further ahead of the reference, and the reference's late push comes when
    the robot's leg is already inclined and short of length. Indexed by progress, the phase (a
    time on the template's clock) is where the template's CoM had come as far past the foot,
    along the stance's mean horizontal direction, as the robot's has now, and never behind the
    clock; velocity and acceleration are the template's at that phase times the phase rate r and
    r² (r = measured forward speed over the template's, at least 1), so the reference stays a
    trajectory of the clock. The stance ends when the phase reaches the template's liftoff.

    Tried on the landing and not kept: the landing leaves with less forward spin, but no more
    jumps complete (docs/humanoid-jump.md, twenty-fifth session).

    Attributes:
        base: the clock-indexed reference (foot-anchored, as
            :meth:`ljump.control.step_planners.PlanStep.reference` gives).
    """

    base: SampledStance

    def __post_init__(self) -> None:
        self._foot_xy = np.asarray(self.base.foot, float)[:2]
        rel = self.base.position[:, :2] - self._foot_xy[None, :]
        heading = self.base.velocity[:, :2].mean(axis=0)
        norm = float(np.linalg.norm(heading))
        self._direction = heading / norm if norm > 0.0 else np.array([1.0, 0.0])
        progress = rel @ self._direction
        # the template's progress rises through the stance; a flat stretch would make the
        # inverse ambiguous, so it is made strictly increasing (1 µm more per sample)
        self._progress = np.maximum.accumulate(progress + 1e-6 * np.arange(len(progress)))
        self._tau = 0.0  # the clock [s] at the last update
        self._phase = 0.0  # the template's clock at that update [s]
        self._rate = 1.0  # d phase / d clock [-]

    @property
    def foot(self) -> np.ndarray:
        return self.base.foot

    @property
    def label(self) -> str:
        return self.base.label

    @property
    def duration(self) -> float:
        """The clock at which the phase reaches the template's liftoff, at the current rate [s]."""
        return self._tau + max(self.base.duration - self._phase, 0.0) / self._rate

    def update(self, t: float, com: np.ndarray, com_velocity: np.ndarray) -> None:
        """Advance the phase to the robot's progress at clock ``t`` [s] (CoM [m], velocity [m/s])."""
        progress = float((np.asarray(com, float)[:2] - self._foot_xy) @ self._direction)
        by_progress = float(np.interp(progress, self._progress, self.base.t))
        self._phase = min(max(self._phase + (t - self._tau), by_progress), self.base.duration)
        self._tau = float(t)
        _, v_plan, _ = self.base.at(self._phase)
        plan_speed = float(v_plan[:2] @ self._direction)
        speed = float(np.asarray(com_velocity, float)[:2] @ self._direction)
        self._rate = max(speed / plan_speed, 1.0) if plan_speed > 0.0 else 1.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phase = self._phase + (t - self._tau) * self._rate
        if phase > self.base.duration:  # past liftoff: the base's ballistic continuation
            return self.base.at(phase)
        p, v, a = self.base.at(phase)
        return p, v * self._rate, a * self._rate**2
