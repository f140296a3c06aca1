"""Running state machine: template references -> :class:`ControlReference` at every tick.

A running humanoid alternates single-leg stance and flight. This module turns the 3D-SLIP
template (and, for the jump, a :class:`~ljump.jump.plan.JumpPlan`) into what the whole-body
controller tracks:

- **stance**: the CoM follows a 3D-SLIP stance trajectory simulated from the *measured*
  touchdown state about the *measured* foot and re-planned from the measured state every 10 ms
  (:class:`SlipStanceReference`; the foot plant's impact would otherwise leave a reference
  that asks for forces off the leg axis). The spring's rest length is lengthened smoothly by the
  amount that brings the liftoff energy back to the gait's (:func:`energy_matched_stance`): the
  template conserves energy, the robot loses some at every foot plant. A half-sine of vertical
  acceleration then aims the flight's apex at the gait's TOF height. The stance ends at the
  reference's liftoff, or earlier when the foot has left the ground (toe-off).
- **flight**: the CoM is ballistic (no force is available); the controller regulates the
  centroidal angular momentum and moves the feet.
- **foot placement** (:class:`FootPlacement`): at every flight tick the apex (TOF) state is
  predicted ballistically from the measured CoM, its error to the gait's TOF goes through the
  dead-beat gain of the return-map Jacobian (:func:`ljump.gait.feedback.foot_placement_gain`),
  and eq. (12) gives the touchdown point from the corrected angles.
- **swing feet** (:class:`SwingTrajectory`): relative to the CoM in x/y (a Hermite curve that
  swings the foot back before touchdown), rise and timed descent in z.
- **jump** (:class:`JumpPlanner`): run steps, then the plan's thrust and landing stances
  re-anchored on the measured approach (optionally re-solved at the apex), then run again.
- **arms**: shoulder pitch against the opposite leg.

Pure NumPy: no MuJoCo, no CasADi (DESIGN §2 import rule). Units SI, world frame, x forward.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ljump.control.controller import ControlReference, FootTarget
from ljump.control.runup import RunUp
from ljump.errors import ConfigError

GRAVITY = 9.81  # [m/s²]
LEGS: tuple[str, str] = ("right", "left")
STANCE_LABELS: tuple[str, ...] = ("run", "thrust", "landing")  # StepRecord.label's values
#: what RunnerSettings.toe_off_stances may name: the stance labels, and "run-on", the running
#: stances after a jump's landing only
TOE_OFF_LABELS: tuple[str, ...] = (*STANCE_LABELS, "run-on")
#: [m/s] bound on RunnerSettings.approach_speed_error: an error perturbs the gait; a run at
#: another speed is another gait (``ljump.sim.plans.running_gait(speed)``).
MAX_APPROACH_SPEED_ERROR = 1.0
MIRROR_Y = np.array([1.0, -1.0, 1.0])  # multiplies a world vector into its left-right mirror
MIRROR_Y.setflags(write=False)


def other(leg: str) -> str:
    """The other leg."""
    return "left" if leg == "right" else "right"


# -- gait description --------------------------------------------------------------------------


@dataclass(frozen=True)
class GaitSpec:
    """The numbers of a periodic 3D-SLIP running gait the running controller needs.

    The TOF state is that of the step whose stance leg is ``leg`` (the other leg's step is its
    mirror image: y, vy and phi change sign).

    Attributes:
        speed: forward speed [m/s].
        leg: stance leg of the step after this TOF.
        tof_height: CoM height at TOF [m].
        tof_vy: lateral CoM velocity at TOF [m/s] (for ``leg``).
        theta, phi: touchdown angles of eq. (12) [rad] (for ``leg``).
        l_td: touchdown leg length, hip to foot [m].
        k_s: leg stiffness [N/m].
        hip_offset: lateral |p_hip_y| [m] (p_hip = [0, -w, 0] for the right leg).
        stance_time, flight_time: [s] per step.
        step_length, step_width: [m] between successive footprints.
        gain: dead-beat foot-placement gain K (2x3) for ``leg``: [dθ, dφ] = K [dz, dvx, dvy].
        mass: total mass [kg].
        g: gravity magnitude [m/s²].
        com_offset: height of the humanoid's CoM above the template's point mass [m]. The
            template puts the hip at CoM height (p_hip has no vertical part); the humanoid's
            CoM is ~7 cm above its hips, so tracking the template CoM with the robot CoM would
            land on a bent knee and compress it far (knee torque ∝ GRF × knee lever). With an
            offset the template's point sits between the CoM and the hips: the robot lands on a
            more extended leg (an offset of the full 7 cm leaves the leg short of reach at
            liftoff; see ``ljump.sim.plans.STEADY_COM_OFFSET``). All template quantities (TOF
            height, placement, stance) are for ``CoM - offset``.
    """

    speed: float
    leg: str
    tof_height: float
    tof_vy: float
    theta: float
    phi: float
    l_td: float
    k_s: float
    hip_offset: float
    stance_time: float
    flight_time: float
    step_length: float
    step_width: float
    gain: np.ndarray
    mass: float = 72.6
    g: float = GRAVITY
    com_offset: float = 0.0

    @property
    def offset(self) -> np.ndarray:
        """Humanoid CoM minus template point mass [m] (vertical)."""
        return np.array([0.0, 0.0, self.com_offset])

    @classmethod
    def from_gait(cls, gait: object, gain: np.ndarray, mass: float, g: float = GRAVITY, com_offset: float = 0.0) -> GaitSpec:
        """Take the fields of a :class:`ljump.gait.running.Gait` (duck-typed) and a gain."""
        return cls(
            speed=float(gait.speed),  # type: ignore[attr-defined]
            leg=str(gait.leg),  # type: ignore[attr-defined]
            tof_height=float(gait.tof_position[2]),  # type: ignore[attr-defined]
            tof_vy=float(gait.tof_velocity[1]),  # type: ignore[attr-defined]
            theta=float(gait.theta),  # type: ignore[attr-defined]
            phi=float(gait.phi),  # type: ignore[attr-defined]
            l_td=float(gait.l_td),  # type: ignore[attr-defined]
            k_s=float(gait.k_s),  # type: ignore[attr-defined]
            hip_offset=abs(float(gait.p_hip[1])),  # type: ignore[attr-defined]
            stance_time=float(gait.stance_time),  # type: ignore[attr-defined]
            flight_time=float(gait.flight_time),  # type: ignore[attr-defined]
            step_length=float(gait.step_length),  # type: ignore[attr-defined]
            step_width=float(gait.step_width),  # type: ignore[attr-defined]
            gain=np.asarray(gain, dtype=float).reshape(2, 3),
            mass=float(mass),
            g=float(g),
            com_offset=float(com_offset),
        )

    def sign(self, leg: str) -> float:
        """+1 for the gait's own leg, -1 for the mirrored one."""
        if leg not in LEGS:
            raise ConfigError(f"leg={leg!r} is not allowed: expected one of {LEGS}")
        return 1.0 if leg == self.leg else -1.0

    def tof_velocity(self, leg: str) -> np.ndarray:
        """Nominal TOF CoM velocity before a ``leg`` stance [m/s]."""
        return np.array([self.speed, self.sign(leg) * self.tof_vy, 0.0])

    def angles(self, leg: str) -> tuple[float, float]:
        """Nominal (theta, phi) of a ``leg`` touchdown [rad]."""
        return self.theta, self.sign(leg) * self.phi

    def leg_gain(self, leg: str) -> np.ndarray:
        """Foot-placement gain of a ``leg`` step (mirrored: phi and vy flip sign)."""
        s = self.sign(leg)
        return np.diag([1.0, s]) @ self.gain @ np.diag([1.0, 1.0, s])

    def p_hip(self, leg: str) -> np.ndarray:
        """CoM-to-hip vector of eq. (12) [m]."""
        return np.array([0.0, self.hip_offset if leg == "left" else -self.hip_offset, 0.0])

    @property
    def energy(self) -> float:
        """Mechanical energy per mass at TOF [J/kg] (the SLIP conserves it)."""
        return 0.5 * (self.speed**2 + self.tof_vy**2) + self.g * self.tof_height

    @property
    def step_time(self) -> float:
        """Stance + flight [s]."""
        return self.stance_time + self.flight_time


# -- stance references -------------------------------------------------------------------------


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


# -- foot placement ----------------------------------------------------------------------------


def ballistic(p: np.ndarray, v: np.ndarray, t: float, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """CoM position and velocity ``t`` seconds after (p, v) in flight."""
    grav = np.array([0.0, 0.0, -g])
    return p + v * t + 0.5 * grav * t * t, v + grav * t


def predicted_apex(p: np.ndarray, v: np.ndarray, g: float = GRAVITY) -> tuple[float, np.ndarray, np.ndarray]:
    """(time to apex [s], apex position, apex velocity) of a ballistic CoM; time may be < 0."""
    t = float(v[2]) / g
    pa, va = ballistic(p, v, t, g)
    return t, pa, va


def time_to_height(p: np.ndarray, v: np.ndarray, height: float, g: float = GRAVITY) -> float | None:
    """Time [s] until a ballistic CoM descends through ``height`` (None if it never gets there)."""
    z, vz = float(p[2]), float(v[2])
    disc = vz * vz + 2.0 * g * (z - height)
    if disc < 0.0:
        return None
    return (vz + math.sqrt(disc)) / g


@dataclass(frozen=True)
class Placement:
    """A planned touchdown.

    Attributes:
        leg: landing leg.
        theta, phi: touchdown angles [rad] (eq. 12).
        foot: touchdown point on the ground [m].
        touchdown_time: predicted touchdown time [s, run clock].
        com: predicted CoM at touchdown [m].
        tof_error: [dz, dvx, dvy] of the predicted apex to the gait's TOF (for ``leg``).
    """

    leg: str
    theta: float
    phi: float
    foot: np.ndarray
    touchdown_time: float
    com: np.ndarray
    tof_error: np.ndarray


@dataclass
class FootPlacement:
    """Step-to-step SLIP foot placement with the dead-beat gain (see module docstring).

    Attributes:
        gait: the gait to return to.
        max_correction: bound on |dθ|, |dφ| [rad] (the linearization's range).
        lane_y: lateral line the runner keeps to [m]; a slow outer loop biases the target
            lateral TOF velocity by ``-lane_gain (y_apex - lane_y)`` [1/s] (the SLIP placement
            alone regulates vy, not y, so y would otherwise random-walk).
        lane_gain: [1/s].
        ground_height: z of the running surface [m].
        speed_target: forward speed to return to [m/s] (default the gait's); the running state
            machine lowers it after a jump and ramps it back (``RunnerSettings.recovery_rate``).
        speed_gain: extra touchdown angle per m/s of apex speed error [rad s/m] (Raibert-style:
            a slow runner places the foot closer under the body and brakes less). The SLIP's
            dead-beat gain alone hardly acts on speed (the template conserves energy); the
            humanoid loses speed in stance, and this term trades height for speed.
        height_gain: extra touchdown angle per m of apex height error [rad/m].
        speed_integral_gain: per step, ``speed_bias += gain · (v* - v_touchdown)`` [-]; the bias
            raises the speed the placement aims at, removing the steady speed error left by
            the proportional term. max_speed_bias bounds it [m/s]; speed_bias is the state.
        pitch_momentum_gain: extra touchdown angle per kg m²/s of forward pitch momentum
            (centroidal k_y, conserved in the flight) above ``pitch_momentum_deadband``
            [rad/(kg m²/s)]. Negative: a body pitching forward lands with the foot closer under
            it. A foot far ahead brakes the body, and a braking force at the sole, below the
            CoM, pitches it further forward; closer in, the stance brakes less.
        pitch_momentum_deadband: [kg m²/s]; below it the term is off.
    """

    gait: GaitSpec
    max_correction: float = 0.15
    lane_y: float = 0.0
    lane_gain: float = 0.3
    ground_height: float = 0.0
    speed_target: float | None = None
    speed_gain: float = 0.0
    height_gain: float = 0.0
    speed_integral_gain: float = 0.0
    max_speed_bias: float = 0.5
    speed_bias: float = 0.0
    pitch_momentum_gain: float = 0.0
    pitch_momentum_deadband: float = 0.0

    def nominal_speed(self) -> float:
        """The forward speed the run returns to [m/s]."""
        return self.gait.speed if self.speed_target is None else float(self.speed_target)

    def update_speed(self, touchdown_speed: float) -> None:
        """Integrate the forward speed error measured at a touchdown [m/s]."""
        err = self.nominal_speed() - float(touchdown_speed)
        self.speed_bias = float(np.clip(self.speed_bias + self.speed_integral_gain * err, -self.max_speed_bias, self.max_speed_bias))

    def tof_error(self, leg: str, apex_position: np.ndarray, apex_velocity: np.ndarray) -> np.ndarray:
        """[dz, dvx, dvy] of an apex state to the gait TOF before a ``leg`` stance."""
        gs = self.gait
        v_nom = gs.tof_velocity(leg)
        v_nom[0] = self.nominal_speed() + self.speed_bias
        # (apex_position is the template point's: GaitSpec.com_offset is already removed)
        vy_target = v_nom[1] - self.lane_gain * (float(apex_position[1]) - self.lane_y)
        return np.array(
            [
                float(apex_position[2]) - (gs.tof_height + self.ground_height),
                float(apex_velocity[0]) - v_nom[0],
                float(apex_velocity[1]) - vy_target,
            ]
        )

    def angles(self, leg: str, error: np.ndarray, pitch_momentum: float = 0.0) -> tuple[float, float]:
        """Corrected (theta, phi) [rad] for a TOF error and the body's forward pitch momentum
        [kg m²/s] (the pitch term is outside the linearization's bound ``max_correction``)."""
        th, ph = self.gait.angles(leg)
        d = self.gait.leg_gain(leg) @ error
        d[0] += self.speed_gain * float(error[1]) + self.height_gain * float(error[0])
        d = np.clip(d, -self.max_correction, self.max_correction)
        pitch = self.pitch_momentum_gain * max(float(pitch_momentum) - self.pitch_momentum_deadband, 0.0)
        return th + float(d[0]) + pitch, ph + float(d[1])

    def plan(self, leg: str, t: float, com: np.ndarray, com_velocity: np.ndarray,
             pitch_momentum: float = 0.0) -> Placement:
        """Touchdown of ``leg`` from a flight state measured at time ``t`` [s], with the
        body's forward pitch momentum ``pitch_momentum`` [kg m²/s] (see :meth:`angles`)."""
        gs = self.gait
        com = np.asarray(com, float) - gs.offset  # the template's point mass
        _, pa, va = predicted_apex(com, com_velocity, gs.g)
        err = self.tof_error(leg, pa, va)
        theta, phi = self.angles(leg, err, pitch_momentum)
        leg_vec = gs.l_td * np.array([math.sin(theta) * math.cos(phi), -math.sin(theta) * math.sin(phi), -math.cos(theta)])
        z_td = self.ground_height + gs.l_td * math.cos(theta)
        dt = time_to_height(com, com_velocity, z_td, gs.g)
        if dt is None:  # the CoM never gets that high: land as soon as possible (at the apex)
            dt = max(float(com_velocity[2]) / gs.g, 0.0)
        p_td, _ = ballistic(com, com_velocity, dt, gs.g)
        foot = p_td + gs.p_hip(leg) + leg_vec
        foot[2] = self.ground_height
        return Placement(leg, theta, phi, foot, t + dt, p_td + gs.offset, err)


# -- swing feet --------------------------------------------------------------------------------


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


# -- the state machine -------------------------------------------------------------------------


@dataclass(frozen=True)
class StepRecord:
    """One stance of the run as the state machine saw it.

    Attributes:
        leg: stance leg; label: ``run`` | ``thrust`` | ``landing``.
        touchdown_time, liftoff_time: [s] (liftoff: end of the stance reference).
        planned_touchdown_time: the touchdown time the foot placement predicted at its last
            re-plan in the flight before (``replan_until`` before it at the latest) [s]; NaN if
            there was none. A touchdown later than this is a late swing foot, or a flight that
            fell short of its prediction.
        foot: measured foot position at touchdown [m]; planned: planned touchdown point [m].
        touchdown_com, touchdown_velocity: measured CoM state at touchdown [m, m/s].
        tof_error: apex error used for the placement (NaN if none).
        liftoff_com, liftoff_velocity: measured CoM state at liftoff [m, m/s].
        reference_liftoff_velocity: the stance reference's liftoff CoM velocity [m/s].
    """

    leg: str
    label: str
    touchdown_time: float
    liftoff_time: float
    foot: tuple[float, float, float]
    planned: tuple[float, float, float]
    touchdown_com: tuple[float, float, float]
    touchdown_velocity: tuple[float, float, float]
    tof_error: tuple[float, float, float]
    liftoff_com: tuple[float, float, float] = (np.nan, np.nan, np.nan)
    liftoff_velocity: tuple[float, float, float] = (np.nan, np.nan, np.nan)
    reference_liftoff_velocity: tuple[float, float, float] = (np.nan, np.nan, np.nan)
    planned_touchdown_time: float = np.nan


class StepPlanner(Protocol):
    """Decides, step by step, how the next stance is referenced (SLIP running or a plan step).

    ``next_label(index)`` names the step ``index`` (0-based count of stances so far), after
    ``steer(index, leg, com, vel)`` has seen the liftoff state before it;
    ``stance(label, t, com, vel, foot)`` builds its stance reference; ``placement(label, leg, t,
    com, vel)`` its touchdown point (``None``: use the SLIP foot placement).
    """

    def next_label(self, index: int) -> str: ...

    def steer(self, index: int, leg: str, com: np.ndarray, vel: np.ndarray) -> None: ...

    def stance(self, label: str, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> StanceReference: ...

    def placement(self, label: str, leg: str, t: float, com: np.ndarray, vel: np.ndarray) -> Placement | None: ...


@dataclass
class SlipRunPlanner:
    """Every step is a steady-running SLIP step, energy-matched to the gait (see module doc).

    The robot does not track its stance reference perfectly (it lifts off a little slower than
    the template), so the energy target carries an integral correction: at every touchdown the
    measured energy deficit to the gait's, ``E* - (|v|²/2 + g z)`` per mass, is added to the
    offset with gain ``energy_gain`` (bounded by ``max_energy_offset``).

    Attributes:
        gait: the gait.
        energy_matching: lengthen the leg in stance to reach the target energy.
        energy_gain: integral gain per step [-].
        max_energy_offset: bound on the offset [J/kg].
        energy_offset: the current offset [J/kg] (state).
        replan_period: stance re-planning period [s] (:class:`SlipStanceReference`); inf: never.
        aim_apex: add the vertical correction that makes each flight peak at the gait's TOF
            height (:meth:`SlipStanceReference._aim_apex`). Without it 0 of 8 six-second runs at
            6 m/s stayed up (flights of 0.05-0.35 s); with it 8 of 8.
    """

    gait: GaitSpec
    energy_matching: bool = True
    energy_gain: float = 0.5
    max_energy_offset: float = 3.0
    energy_offset: float = 0.0
    replan_period: float = 0.01
    speed_target: float | None = None
    aim_apex: bool = True

    def set_speed_target(self, speed: float | None) -> None:
        """Run at ``speed`` [m/s] instead of the gait's (``None``: the gait's): the energy target
        changes by the kinetic energy difference."""
        self.speed_target = None if speed is None else float(speed)

    def target_energy(self) -> float:
        """Energy per mass the stances aim at, before the integral offset [J/kg]."""
        gs = self.gait
        if self.speed_target is None:
            return gs.energy
        return gs.energy - 0.5 * (gs.speed**2 - self.speed_target**2)

    def next_label(self, index: int) -> str:
        return "run"

    def steer(self, index: int, leg: str, com: np.ndarray, vel: np.ndarray) -> None:
        """Nothing to decide: every step runs."""

    def stance(self, label: str, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> StanceReference:
        gs = self.gait
        if not self.energy_matching:
            st = slip_stance(np.asarray(com, float) - gs.offset, vel, foot, gs.k_s, gs.mass, g=gs.g)
            return SampledStance(st.t, st.position + gs.offset, st.velocity, st.acceleration, st.foot)
        ground = float(foot[2])
        measured = 0.5 * float(vel @ vel) + gs.g * (float(com[2]) - gs.com_offset - ground)
        nominal = self.target_energy()
        self.energy_offset = float(
            np.clip(self.energy_offset + self.energy_gain * (nominal - measured), -self.max_energy_offset, self.max_energy_offset)
        )
        target = nominal + self.energy_offset + gs.g * ground
        return SlipStanceReference.at_touchdown(
            com, vel, foot, gs.k_s, gs.mass, target, g=gs.g, offset=gs.offset, replan_period=self.replan_period,
            apex_height=gs.tof_height + ground if self.aim_apex else None,
        )

    def placement(self, label: str, leg: str, t: float, com: np.ndarray, vel: np.ndarray) -> Placement | None:
        return None


@dataclass(frozen=True)
class PlanStep:
    """A stance of a :class:`~ljump.jump.plan.JumpPlan` (thrust or landing), foot-relative.

    Attributes:
        label: ``thrust`` | ``landing``; leg: its stance leg.
        t: stance clock [s] (0 at touchdown); com_rel: CoM - foot [m] (n, 3);
        velocity, acceleration: CoM [m/s, m/s²] (n, 3).
        touchdown_height: template CoM height at touchdown [m].
        foot_rel: foot - CoM at touchdown [m].
        plan_foot: foot position in the plan's world [m]; touchdown_time: plan clock [s].
    """

    label: str
    leg: str
    t: np.ndarray
    com_rel: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    touchdown_height: float
    foot_rel: np.ndarray
    plan_foot: np.ndarray
    touchdown_time: float

    @classmethod
    def from_plan(cls, plan: object, label: str) -> PlanStep:
        """Cut the ``label`` stance out of a JumpPlan (duck-typed: segments, contacts, arrays)."""
        segs = [s for s in plan.segments if s.kind == "stance" and s.step == label]  # type: ignore[attr-defined]
        if len(segs) != 1:
            raise ConfigError(f"the jump plan must have exactly one {label!r} stance, found {len(segs)}")
        seg = segs[0]
        contact = plan.contacts[seg.contact]  # type: ignore[attr-defined]
        t_plan = np.asarray(plan.t)  # type: ignore[attr-defined]
        sel = (t_plan >= seg.t_start - 1e-12) & (t_plan <= seg.t_end + 1e-12)
        foot = np.asarray(contact.position, float)
        pos = np.asarray(plan.com_position)[sel]  # type: ignore[attr-defined]
        return cls(
            label=label,
            leg=str(contact.foot),
            t=t_plan[sel] - seg.t_start,
            com_rel=pos - foot[None, :],
            velocity=np.asarray(plan.com_velocity)[sel],  # type: ignore[attr-defined]
            acceleration=np.asarray(plan.com_acceleration)[sel],  # type: ignore[attr-defined]
            touchdown_height=float(pos[0, 2]),
            foot_rel=foot - pos[0],
            plan_foot=foot,
            touchdown_time=float(seg.t_start),
        )

    @classmethod
    def from_step(cls, step: object, label: str, leg: str, mass: float, g: float = GRAVITY) -> PlanStep:
        """A re-simulated template step (:class:`ljump.jump.simulate.SimulatedStep`,
        duck-typed: t, com_position, com_velocity, grf, foot_position, flight_time) as a plan
        stance; its acceleration is ``grf / mass - g``."""
        pos = np.asarray(step.com_position, float)  # type: ignore[attr-defined]
        foot = np.asarray(step.foot_position, float)  # type: ignore[attr-defined]
        acc = np.asarray(step.grf, float) / mass + np.array([0.0, 0.0, -g])  # type: ignore[attr-defined]
        return cls(
            label=label, leg=leg, t=np.asarray(step.t, float), com_rel=pos - foot[None, :],  # type: ignore[attr-defined]
            velocity=np.asarray(step.com_velocity, float), acceleration=acc,  # type: ignore[attr-defined]
            touchdown_height=float(pos[0, 2]), foot_rel=foot - pos[0], plan_foot=foot,
            touchdown_time=float(step.flight_time),  # type: ignore[attr-defined]
        )

    def mirrored(self) -> PlanStep:
        """The same stance on the other leg: every lateral (y) component negated. The 3D-SLIP
        is mirror-symmetric, so this is the plan of the mirrored approach."""
        flip = MIRROR_Y
        return PlanStep(
            label=self.label, leg=other(self.leg), t=self.t.copy(), com_rel=self.com_rel * flip,
            velocity=self.velocity * flip, acceleration=self.acceleration * flip,
            touchdown_height=self.touchdown_height, foot_rel=self.foot_rel * flip,
            plan_foot=self.plan_foot * flip, touchdown_time=self.touchdown_time,
        )

    def reference(self, foot: np.ndarray, com: np.ndarray, offset: np.ndarray) -> SampledStance:
        """The stance reference about the measured ``foot``, for the robot CoM (``offset`` above
        the template point). The measured touchdown CoM ``com`` differs from the plan's; that
        difference is blended out linearly over the stance, so the reference starts where the
        robot is and ends on the plan's liftoff state relative to the foot."""
        pos = np.asarray(foot, float)[None, :] + self.com_rel + np.asarray(offset, float)[None, :]
        delta = np.asarray(com, float) - pos[0]
        dur = float(self.t[-1])
        w = 1.0 - self.t / dur
        pos = pos + w[:, None] * delta[None, :]
        vel = self.velocity - delta[None, :] / dur
        return SampledStance(self.t.copy(), pos, vel, self.acceleration.copy(), np.asarray(foot, float).copy(), self.label)


@dataclass
class JumpPlanner:
    """Run (SLIP steps), then the plan's thrust and landing stances, then run again.

    Step ``index`` (0-based count of stances): ``< steps_before`` run, ``steps_before`` thrust,
    ``steps_before + 1`` landing, then run. With ``runup`` the thrust's stance is chosen during
    the approach instead (:class:`~ljump.control.runup.RunUp`, decided at each liftoff by
    :meth:`steer`). A thrust on the other leg than the plan's runs the mirrored plan
    (:meth:`PlanStep.mirrored`, and the re-solves below on the mirrored state).

    With ``replan`` (template apex position, velocity -> new thrust and landing steps, or
    ``None`` to keep the plan), the thrust and landing are re-solved once, at the measured apex
    before the thrust (``replans`` records it). Thrust and landing touchdowns are placed
    relative to the predicted touchdown CoM as in the plan (same foot - CoM vector, the plan's
    touchdown height), so the plan is re-anchored on the robot's actual approach.

    Attributes:
        run: the SLIP planner of the running steps.
        thrust, landing: the plan's stances.
        steps_before: running stances before the thrust (without ``runup``).
        runup: the take-off board and the stances that may be the thrust (``None``: the
            thrust is stance ``steps_before``).
        offset: robot CoM minus template point [m] (:attr:`GaitSpec.offset`).
        ground_height: [m].
        aim_landing_apex: add to the landing stance the vertical push (:func:`aimed_at_apex`)
            that makes the flight after it peak at the running gait's TOF height. The humanoid's
            landing (least squares, liftoff leg <= 1 m) lifts off at +0.3 m/s where running
            needs ~1.1: the first running step after it came 0.14 s late and the body fell.
        before_replan: called as ``before_replan(step, com, com_velocity)`` with ``step``
            ``"thrust"`` or ``"landing"`` and the robot CoM [m] and its velocity [m/s] of the
            tick, once per step, when that step's re-solve is about to run (its ``replan`` /
            ``replan_landing`` is set and it has not run yet; the thrust's at the apex, as the
            CoM starts to fall). The re-solve reads the planner's fields after the call, so the
            hook may change them (``None`` for the step's re-solve skips it). A caller's view
            of the run at that point, e.g. to fork it (examples/08); ``None``: no call.
    """

    run: SlipRunPlanner
    thrust: PlanStep
    landing: PlanStep
    steps_before: int = 6
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ground_height: float = 0.0
    replan: Callable[[np.ndarray, np.ndarray], tuple[PlanStep, PlanStep] | None] | None = None
    replans: list[dict[str, object]] = field(default_factory=list)
    replan_landing: Callable[[np.ndarray, np.ndarray], PlanStep | None] | None = None
    aim_landing_apex: bool = True
    runup: RunUp | None = None
    before_replan: Callable[[str, np.ndarray, np.ndarray], None] | None = None

    def __post_init__(self) -> None:
        if self.steps_before < 0:
            raise ConfigError(f"steps_before={self.steps_before!r} is not allowed: expected a number >= 0")
        self._replanned = False
        self._landing_replanned = False
        self._mirrored = False  # the thrust is on the other leg than the plan's
        #: stance index of the thrust; with a run-up, None until :meth:`steer` decides it
        self.thrust_index: int | None = self.steps_before if self.runup is None else None
        self.steering: dict[str, object] | None = None  # the run-up's decision (sim.json)
        self._first_apex_x: float | None = None  # [m] the first flight apex steer() saw
        self._strides_seen = 0  # apex-to-apex strides since then

    def steer(self, index: int, leg: str, com: np.ndarray, vel: np.ndarray) -> None:
        """At a liftoff: whether stance ``index`` (on ``leg``, after the flight from ``com``,
        ``vel`` [m, m/s]) is the thrust (with :attr:`runup`, see
        :class:`~ljump.control.runup.RunUp`); a thrust on the other leg than the plan's takes
        the mirrored plan."""
        if self.thrust_index is None:
            assert self.runup is not None
            apex_x = self.apex_x(com, vel)
            stride = self._mean_stride(apex_x, float(vel[0]))
            if not self.runup.thrust_now(index, apex_x, stride):
                return
            self.thrust_index = index
            self.steering = {"thrust_index": index, "leg": leg, "apex_x": apex_x, "stride": stride,
                             "lead_error": self.runup.lead_error(apex_x)}
        if index == self.thrust_index and leg != self.thrust.leg:
            self._mirrored = not self._mirrored
            self.thrust, self.landing = self.thrust.mirrored(), self.landing.mirrored()

    def _mean_stride(self, apex_x: float, speed: float) -> float:
        """The stride to the next apex [m]: the mean apex-to-apex distance since the first apex
        :meth:`steer` saw, ``apex_x`` [m] being the latest (before any: the gait's step at
        ``speed`` [m/s]). A single apex-to-apex distance scatters: a high flight peaks late, a
        low one early (0.82-1.36 m in one approach, against a mean of 1.09 m). With the last
        one as the stride, the 0.3 m/s slow approach passed over the stance 0.415 m short of
        the calibrated lead (half its 0.82 m stride: 0.411 m) and took the next, 0.92 m past
        it, where the re-solve found no thrust on the board (docs/humanoid-jump.md,
        twentieth session)."""
        if self._first_apex_x is None:
            self._first_apex_x = apex_x
            return speed * self.run.gait.step_time
        self._strides_seen += 1
        return (apex_x - self._first_apex_x) / self._strides_seen

    def apex_x(self, com: np.ndarray, vel: np.ndarray) -> float:
        """Forward position [m] of the apex of the ballistic flight from the robot CoM ``com``
        with velocity ``vel`` [m, m/s] (the template point's, which has the same x)."""
        _, apex, _ = predicted_apex(np.asarray(com, float) - self.offset, np.asarray(vel, float), self.run.gait.g)
        return float(apex[0])

    @property
    def mirrored(self) -> bool:
        """Whether the thrust is on the other leg than the plan's (the plan runs mirrored)."""
        return self._mirrored

    def _solve_mirrored(self, solve: Callable[[np.ndarray, np.ndarray], object],
                        apex: np.ndarray, velocity: np.ndarray) -> object:
        """``solve`` on the state mirrored to the plan's leg when the thrust is on the other
        leg; its result (a PlanStep or a tuple of them, or None) mirrored back."""
        if not self._mirrored:
            return solve(apex, velocity)
        new = solve(apex * MIRROR_Y, velocity * MIRROR_Y)
        if new is None:
            return None
        if isinstance(new, PlanStep):
            return new.mirrored()
        return tuple(step.mirrored() for step in new)  # type: ignore[attr-defined]

    def _timed_replan(self, step: str, solve: Callable[[np.ndarray, np.ndarray], object],
                      apex: np.ndarray, velocity: np.ndarray) -> object:
        """``solve(apex, velocity)``, recorded in :attr:`replans` with its wall time [s]."""
        start = time.perf_counter()
        new = self._solve_mirrored(solve, apex, velocity)
        self.replans.append({"step": step, "apex": apex.tolist(), "velocity": velocity.tolist(),
                             "ok": new is not None, "wall_time": time.perf_counter() - start})
        return new

    def _maybe_replan(self, com: np.ndarray, vel: np.ndarray) -> None:
        """At the apex before the thrust, re-solve thrust and landing from the measured state."""
        if self.replan is None or self._replanned or float(vel[2]) > 0.0:
            return
        self._replanned = True
        if self.before_replan is not None:
            self.before_replan("thrust", com, vel)
        if self.replan is None:  # the hook may have turned the re-solve off
            return
        new = self._timed_replan("thrust", self.replan, np.asarray(com, float) - self.offset, np.asarray(vel, float))
        if new is not None:
            self.thrust, self.landing = new  # type: ignore[misc]

    def _maybe_replan_landing(self, com: np.ndarray, vel: np.ndarray) -> None:
        """Once, in the jump's flight: re-solve the landing from the apex of the measured flight."""
        if self.replan_landing is None or self._landing_replanned:
            return
        self._landing_replanned = True
        if self.before_replan is not None:
            self.before_replan("landing", com, vel)
        if self.replan_landing is None:  # the hook may have turned the re-solve off
            return
        _, apex, apex_velocity = predicted_apex(np.asarray(com, float) - self.offset, np.asarray(vel, float), self.run.gait.g)
        new = self._timed_replan("landing", self.replan_landing, apex, apex_velocity)
        if new is not None:
            self.landing = new  # type: ignore[assignment]

    @classmethod
    def from_plan(
        cls, plan: object, run: SlipRunPlanner, steps_before: int = 6, offset: float | None = None,
        runup: RunUp | None = None,
    ) -> JumpPlanner:
        """Planner of ``plan``'s thrust and landing; ``offset`` [m] defaults to the gait's."""
        off = run.gait.offset if offset is None else np.array([0.0, 0.0, float(offset)])
        return cls(run, PlanStep.from_plan(plan, "thrust"), PlanStep.from_plan(plan, "landing"), steps_before, off,
                   runup=runup)

    def set_speed_target(self, speed: float | None) -> None:
        self.run.set_speed_target(speed)

    def next_label(self, index: int) -> str:
        if self.thrust_index is not None and index == self.thrust_index:
            return "thrust"
        if self.thrust_index is not None and index == self.thrust_index + 1:
            return "landing"
        return "run"

    def _step(self, label: str) -> PlanStep:
        return self.thrust if label == "thrust" else self.landing

    def stance(self, label: str, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> StanceReference:
        if label == "run":
            return self.run.stance(label, t, com, vel, foot)
        ref = self._step(label).reference(foot, com, self.offset)
        if label == "landing" and self.aim_landing_apex:
            gs = self.run.gait
            ref = aimed_at_apex(ref, gs.tof_height + gs.com_offset + float(foot[2]), gs.g)
        return ref

    def placement(self, label: str, leg: str, t: float, com: np.ndarray, vel: np.ndarray) -> Placement | None:
        if label == "run":
            return None
        if label == "thrust":
            self._maybe_replan(com, vel)
        if label == "landing":
            self._maybe_replan_landing(com, vel)
        step = self._step(label)
        g = self.run.gait.g
        p = np.asarray(com, float) - self.offset
        dt = time_to_height(p, vel, step.touchdown_height + self.ground_height, g)
        if dt is None:
            dt = max(float(vel[2]) / g, 0.0)
        p_td, _ = ballistic(p, np.asarray(vel, float), dt, g)
        foot = p_td + step.foot_rel
        foot[2] = self.ground_height
        return Placement(leg, float("nan"), float("nan"), foot, t + dt, p_td + self.offset, np.full(3, np.nan))


@dataclass(frozen=True)
class RunnerSettings:
    """Tunables of :class:`RunningStateMachine`.

    Attributes:
        swing_height: swing-foot apex above the ground [m].
        descent_speed: downward sole speed at the planned touchdown [m/s].
        retraction: touchdown foot velocity relative to the CoM, as a fraction of -v_com
            (1: the foot lands at rest on the ground; 0: it lands moving with the body) [-].
        min_flight: a touchdown is accepted this long after liftoff at the earliest [s].
        replan_until: stop re-planning the touchdown point this long before touchdown [s].
        arm_gain: shoulder pitch per metre of opposite-foot lead [rad/m].
        elbow: elbow flexion while running [rad] (negative = flexed).
        max_arm: bound on the shoulder pitch swing [rad].
        liftoff_pitch: toe-down pitch of the swing foot just after liftoff [rad].
        touchdown_clearance: the swing sole's planned touchdown height above the ground [m]: a
            sole that lags its target by a few cm (it does, in flight) then lands on time.
        jump_touchdown_clearance: the same for the thrust touchdown (and the landing's, unless
            ``landing_touchdown_clearance`` is set) [m]. At 0 the thrust foot lands early and
            ~0.2 m short of its plan (the body runs over it, the thrust brakes too little and the
            span is 70-85% of the plan's); 3 cm: 96-98%.
        landing_touchdown_clearance: the same for the landing touchdown [m]; ``None``: the
            thrust's. Set at the thrust's liftoff, when the landing foot's swing is aimed.
        early_touchdown: a contact more than this long before the planned touchdown is a
            stumble (toe drag), not a touchdown: the swing goes on [s].
        toe_off_stances: the stance labels (``run``, ``thrust``, ``landing``) in which a stance
            foot may roll onto its toes, when the controller does toe-off at all
            (:attr:`ControlReference.toe_off`); ``run-on``: the running stances after a jump's
            landing only. Toe-off in the running stances removes their liftoff shortfall, but
            the jump, tuned on flat feet, completes less often behind it (docs/humanoid-jump.md,
            fourteenth session).
        toe_off_ramp_stances, toe_off_ramp_shift: after a jump's landing, the k-th running
            stance's toe-off margin is shifted by ``toe_off_ramp_shift * (1 - k / n)`` [rad]
            (:attr:`ControlReference.toe_off_shift`), n = ``toe_off_ramp_stances`` (0: no
            shift). A foot that rolls at once behind a flat-footed landing swings the leaning
            body back and the run-on falls (9 of 32 jittered jumps); rolling later in the
            first stances and at the stop from the n-th on (n = 4) completed 45 of 64, against
            44 on flat feet, with less ankle-stop impulse (docs/humanoid-jump.md, sixteenth
            session).
        approach_lean, approach_lean_from: extra forward pitch of the torso's target [rad]
            from the running stance with index ``approach_lean_from`` (0-based) on, through
            the flight into the thrust of a run-jump-run (:class:`JumpPlanner`; a steady run
            never leans); the target is upright again from the thrust's touchdown. A
            flat-footed approach reaches the
            thrust with the torso pitched ~25 deg forward, and the thrust's QP spends that lean
            against the forward spin of its second half (the thrust leaves with the pitch
            momentum it came with); a toe-off approach arrives upright and its thrust adds
            ~14 kg m²/s of forward spin. 0.4 rad from the sixth stance (index 5) on gave the
            toe-off approach's thrust -1.2 instead of +17.3 kg m²/s and 12 instead of 10 of 32
            jittered jumps (docs/humanoid-jump.md, seventeenth session).
        jump_tuck_height: the thrust leg's sole height above the ground at the end of its
            swing in the jump's flight [m] (its horizontal path is the running schedule's).
        contact_loss_time, min_stance_fraction: the stance ends early when the stance foot has
            reported no contact for ``contact_loss_time`` [s] after ``min_stance_fraction`` of
            the reference's duration with the CoM rising (the foot plant's bounce also opens
            the contact for a few ms). The robot's leg runs out of reach (toe-off) before the
            template's does; a stance that goes on after that makes the QP push a foot that is
            in the air, and the foot slams back: at 6 m/s that ghost stance gave the body half
            of its liftoff pitch momentum (~8 of ~18 kg m²/s).
        recovery_rate: after a jump's landing or a release more than this off the gait's
            speed, the run aims at the speed it has and moves that aim this much per step
            towards the gait's [m/s per step]. Asking for the gait's speed at once places the
            foot far under the body (or far ahead, braking) and the next steps stumble: after
            a landing at 6.3-6.6 m/s, braking to 6 m/s at once completed 8 and 8 of 32 jittered
            run-jump-runs over the pit, ramped down 11 and 12 of 32.
        approach_speed_error: the run aims at the gait's speed plus this [m/s] from the
            release until the jump's landing (a run without a jump: throughout), with no ramp
            back: issue 8's "±0.3 m/s error in approach speed" held over the whole approach.
            A release off the gait's speed alone is gone within two stances (the ramp above):
            released 0.3 m/s fast, the jump's approach averaged 5.79 m/s against the
            unperturbed 5.91 (docs/humanoid-jump.md, twentieth session).
    """

    swing_height: float = 0.35
    descent_speed: float = 0.6
    retraction: float = 0.5
    min_flight: float = 0.05
    replan_until: float = 0.04
    arm_gain: float = 1.2
    elbow: float = -1.2
    max_arm: float = 0.7
    liftoff_pitch: float = 0.5
    recovery_rate: float = 0.15
    early_touchdown: float = 0.04
    touchdown_clearance: float = 0.0
    jump_touchdown_clearance: float = 0.03
    landing_touchdown_clearance: float | None = None
    contact_loss_time: float = 0.008
    jump_tuck_height: float = 0.3
    min_stance_fraction: float = 0.6
    toe_off_stances: tuple[str, ...] = STANCE_LABELS
    toe_off_ramp_stances: int = 0
    toe_off_ramp_shift: float = -0.2
    approach_lean: float = 0.0
    approach_lean_from: int = 5
    approach_speed_error: float = 0.0

    def __post_init__(self) -> None:
        if set(self.toe_off_stances) - set(TOE_OFF_LABELS):
            raise ConfigError(
                f"toe_off_stances={','.join(self.toe_off_stances)!r} is not allowed: "
                f"expected labels among {','.join(TOE_OFF_LABELS)}"
            )
        if self.toe_off_ramp_stances < 0:
            raise ConfigError(f"toe_off_ramp_stances={self.toe_off_ramp_stances!r} is not allowed: expected a number >= 0")
        if self.approach_lean_from < 0:
            raise ConfigError(f"approach_lean_from={self.approach_lean_from!r} is not allowed: expected a whole number >= 0")
        if self.landing_touchdown_clearance is not None and not (0.0 <= self.landing_touchdown_clearance <= 0.2):
            raise ConfigError(f"landing_touchdown_clearance={self.landing_touchdown_clearance!r} is not allowed: "
                              "expected a height in [0, 0.2] m (or None: the thrust's)")
        if not (math.isfinite(self.approach_lean) and abs(self.approach_lean) < 0.5 * math.pi):
            raise ConfigError(f"approach_lean={self.approach_lean!r} is not allowed: expected a pitch in (-pi/2, pi/2) rad")
        if not (math.isfinite(self.approach_speed_error) and abs(self.approach_speed_error) <= MAX_APPROACH_SPEED_ERROR):
            raise ConfigError(
                f"approach_speed_error={self.approach_speed_error!r} is not allowed: "
                f"expected a speed within ±{MAX_APPROACH_SPEED_ERROR} m/s"
            )

    def clearance(self, label: str) -> float:
        """The swing sole's planned touchdown height above the ground [m] for a touchdown
        into the stance labelled ``label``."""
        if label == "landing" and self.landing_touchdown_clearance is not None:
            return self.landing_touchdown_clearance
        return self.jump_touchdown_clearance if label in ("thrust", "landing") else self.touchdown_clearance

    def torso_lean(self, label: str, phase: str, steps: Sequence[StepRecord]) -> float:
        """Extra forward pitch of the torso's target [rad] while the state machine is in
        ``phase`` (``flight`` or ``stance``) before the stance labelled ``label``, after the
        completed ``steps`` (see :attr:`approach_lean`)."""
        if self.approach_lean == 0.0 or len(steps) < self.approach_lean_from:
            return 0.0
        if any(st.label == "thrust" for st in steps) or (phase == "stance" and label == "thrust"):
            return 0.0
        return self.approach_lean

    def toe_off(self, label: str, steps: Sequence[StepRecord]) -> tuple[bool, float]:
        """Whether a stance foot may roll onto its toes in the stance labelled ``label`` that
        follows the completed ``steps``, and the shift of its toe-off margin [rad]."""
        labels = [st.label for st in steps]
        run_on = label == "run" and "landing" in labels
        allowed = label in self.toe_off_stances or (run_on and "run-on" in self.toe_off_stances)
        if not (allowed and run_on and self.toe_off_ramp_stances):
            return allowed, 0.0
        k = len(labels) - labels.index("landing") - 1  # running stances since the landing
        return allowed, self.toe_off_ramp_shift * max(0.0, 1.0 - k / self.toe_off_ramp_stances)


@dataclass
class RunningStateMachine:
    """Flight/stance state machine of a run: the per-tick reference provider.

    It starts in flight (the robot is released at a TOF state) with ``first_leg`` landing
    next. Touchdown = the expected foot reports contact after ``min_flight``; liftoff = the end
    of the stance reference. Swing feet follow :class:`SwingTrajectory`, re-targeted from the
    foot placement while in flight.

    Args:
        gait: the gait (placement and nominal timing).
        planner: stance references per step (SLIP running or a jump plan).
        first_leg: the leg of the first touchdown.
        settings: tunables.
        placement: the foot placement (default: dead-beat SLIP placement of ``gait``).
        arm_nominal: nominal arm joint targets (arm_joints order: right sp, sr, elbow, left ...).
    """

    gait: GaitSpec
    planner: StepPlanner
    first_leg: str = "right"
    settings: RunnerSettings = field(default_factory=RunnerSettings)
    placement: FootPlacement | None = None
    arm_nominal: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.first_leg not in LEGS:
            raise ConfigError(f"first_leg={self.first_leg!r} is not allowed: expected one of {LEGS}")
        if self.placement is None:
            self.placement = FootPlacement(self.gait)
        self.phase = "flight"
        self.next_leg = self.first_leg
        self.stance_leg: str | None = None
        self.stance_ref: StanceReference | None = None
        self.t_phase = 0.0
        self.steps: list[StepRecord] = []
        self.swing: dict[str, SwingTrajectory] = {}
        self.current_placement: Placement | None = None
        self.events: list[tuple[str, float]] = []
        self._td_record: dict[str, object] = {}
        self._label = self.planner.next_label(0)
        self._no_contact_since: float | None = None
        self._pitch_momentum = 0.0  # [kg m²/s] the body's k_y, as last given to reference()

    @property
    def label(self) -> str:
        """Label of the current / next stance (``run``, ``thrust``, ``landing``)."""
        return self._label

    def torso_lean(self) -> float:
        """Extra forward pitch of the torso's target at this tick [rad]
        (:meth:`RunnerSettings.torso_lean`); 0 in a run without a jump, which has no thrust to
        lean into."""
        if not isinstance(self.planner, JumpPlanner):
            return 0.0
        return self.settings.torso_lean(self._label, self.phase, self.steps)

    # -- helpers -----------------------------------------------------------------------------

    def nominal_touchdown_rel(self, leg: str) -> np.ndarray:
        """Foot - CoM at a nominal ``leg`` touchdown (eq. 12 with the gait angles) [m]."""
        gs = self.gait
        th, ph = gs.angles(leg)
        leg_vec = gs.l_td * np.array([math.sin(th) * math.cos(ph), -math.sin(th) * math.sin(ph), -math.cos(th)])
        return gs.p_hip(leg) + leg_vec - gs.offset

    def _end_velocity(self, com_velocity: np.ndarray) -> np.ndarray:
        return -self.settings.retraction * np.asarray(com_velocity, float)[:2]

    def start(self, t: float, com: np.ndarray, com_velocity: np.ndarray, feet: Mapping[str, np.ndarray]) -> None:
        """Initialise at release (in flight): swing trajectories from the current foot positions.

        The feet are taken as moving with the body (zero joint velocities at release).
        """
        gs = self.gait
        s = self.settings
        self.t_phase = t
        self.phase = "flight"
        # Released off the gait's speed: start at the release speed and ramp (see
        # RunnerSettings.recovery_rate). Aiming at the gait's speed from the first step, 9 and
        # 6 of 16 six-second runs released 0.3 m/s slow completed (two batches; the falls at
        # steps 5-6); ramped, 11 and 14 of 16. 0.3 m/s fast: 15 of 16 either way.
        if s.approach_speed_error != 0.0:  # held until the landing, whatever the release
            self._set_speed_target(gs.speed + s.approach_speed_error)
        else:
            self._aim_at_measured_speed(float(com_velocity[0]))
        pl = self._plan(t, com, com_velocity)
        lead, trail = self.next_leg, other(self.next_leg)
        zero = np.zeros(2)
        f_lead = np.asarray(feet[lead], float)
        f_trail = np.asarray(feet[trail], float)
        ground = self.placement.ground_height + self.settings.touchdown_clearance  # type: ignore[union-attr]
        self.swing[lead] = SwingTrajectory(
            (f_lead - com)[:2], zero, float(f_lead[2]), t, (pl.foot - pl.com)[:2], self._end_velocity(com_velocity),
            pl.touchdown_time, ground, apex_z=0.0, descent_speed=s.descent_speed,
        )
        self.swing[trail] = SwingTrajectory(
            (f_trail - com)[:2], zero, float(f_trail[2]), t, self.nominal_touchdown_rel(trail)[:2],
            self._end_velocity(com_velocity), pl.touchdown_time + gs.step_time, ground,
            apex_z=ground + s.swing_height, descent_speed=s.descent_speed,
        )
        self.current_placement = pl

    def _plan(self, t: float, com: np.ndarray, vel: np.ndarray) -> Placement:
        custom = self.planner.placement(self._label, self.next_leg, t, com, vel)
        if custom is not None:
            return custom
        return self.placement.plan(self.next_leg, t, com, vel, self._pitch_momentum)  # type: ignore[union-attr]

    def _set_speed_target(self, speed: float | None) -> None:
        self.placement.speed_target = speed  # type: ignore[union-attr]
        self.placement.speed_bias = 0.0  # type: ignore[union-attr]
        setter = getattr(self.planner, "set_speed_target", None)
        if setter is not None:
            setter(speed)

    def _holding_approach_speed(self) -> bool:
        """The aim is held at the approach's speed error: one is set and no landing is done."""
        return self.settings.approach_speed_error != 0.0 and all(st.label != "landing" for st in self.steps)

    def _near_gait_speed(self, speed: float) -> bool:
        """``speed`` [m/s] is within one ``recovery_rate`` of the gait's."""
        return abs(speed - self.gait.speed) <= self.settings.recovery_rate

    def _aim_at_measured_speed(self, speed: float) -> None:
        """After a release or a landing at ``speed`` [m/s]: aim the next steps at it if it is
        more than ``recovery_rate`` off the gait's (then :meth:`_ramp_speed_target` brings the
        aim back step by step), else at the gait's own."""
        self._set_speed_target(None if self._near_gait_speed(speed) else speed)

    def _ramp_speed_target(self, speed: float) -> None:
        """Aim the next steps at ``speed`` [m/s] moved ``recovery_rate`` towards the gait's
        speed; within one rate of it, at the gait's own (speed target ``None``)."""
        if self._near_gait_speed(speed):
            self._set_speed_target(None)
        else:
            self._set_speed_target(speed + math.copysign(self.settings.recovery_rate, self.gait.speed - speed))

    def arm_targets(self, com: np.ndarray, feet: Mapping[str, np.ndarray]) -> np.ndarray:
        """Shoulder pitch against the opposite foot's lead (positive pitch = arm back)."""
        s = self.settings
        base = np.zeros(6) if self.arm_nominal is None else np.asarray(self.arm_nominal, float).copy()
        out = base.copy()
        for k, side in enumerate(("right", "left")):
            lead = float(feet[other(side)][0] - com[0])
            out[3 * k + 0] = base[3 * k + 0] + float(np.clip(-s.arm_gain * lead, -s.max_arm, s.max_arm))
            out[3 * k + 2] = s.elbow
        return out

    # -- per tick ----------------------------------------------------------------------------

    def reference(
        self,
        t: float,
        com: np.ndarray,
        com_velocity: np.ndarray,
        feet: Mapping[str, np.ndarray],
        touching: Mapping[str, bool],
        angular_momentum: np.ndarray | None = None,
    ) -> ControlReference:
        """Advance the state machine with the measurements of this tick and give the reference.

        Args:
            t: time [s]; com, com_velocity: measured CoM [m, m/s];
            feet: measured sole positions [m]; touching: measured foot contact flags;
            angular_momentum: measured centroidal angular momentum [kg m²/s, world axes]; its
                pitch (y) component enters the running placements
                (:attr:`FootPlacement.pitch_momentum_gain`). ``None``: taken as zero.
        """
        s = self.settings
        self._pitch_momentum = 0.0 if angular_momentum is None else float(np.asarray(angular_momentum, float)[1])
        gs = self.gait
        com = np.asarray(com, float)
        com_velocity = np.asarray(com_velocity, float)
        if self.phase == "flight":
            leg = self.next_leg
            pl = self.current_placement
            expected = pl is None or t >= pl.touchdown_time - s.early_touchdown
            if touching.get(leg, False) and t - self.t_phase >= s.min_flight and expected:
                self._touchdown(t, com, com_velocity, np.asarray(feet[leg], float))
            else:
                pl = self.current_placement
                if pl is None or pl.touchdown_time - t > s.replan_until:
                    pl = self._plan(t, com, com_velocity)
                    self.current_placement = pl
                    self.swing[leg].retarget(t, pl.foot - pl.com, pl.touchdown_time, self._end_velocity(com_velocity))
                    trail = other(leg)
                    if trail in self.swing:
                        self.swing[trail].retarget(
                            t, self.nominal_touchdown_rel(trail), pl.touchdown_time + gs.step_time
                        )
        if self.phase == "stance":
            assert self.stance_ref is not None and self.stance_leg is not None
            tau = t - self.t_phase
            update = getattr(self.stance_ref, "update", None)
            if update is not None:
                update(tau, com, com_velocity)
            if touching.get(self.stance_leg, False):
                self._no_contact_since = None
            elif self._no_contact_since is None:
                self._no_contact_since = t
            lost = (
                self._no_contact_since is not None
                and t - self._no_contact_since >= s.contact_loss_time - 1e-9
                and tau >= s.min_stance_fraction * self.stance_ref.duration
                and float(com_velocity[2]) > 0.0
            )
            if tau >= self.stance_ref.duration or lost:
                self._liftoff(t, com, com_velocity, feet)
            else:
                p, v, a = self.stance_ref.at(tau)
                swing_leg = other(self.stance_leg)
                targets = {swing_leg: self.swing[swing_leg].at(t, com, com_velocity, a)} if swing_leg in self.swing else {}
                toe_off, shift = s.toe_off(self._label, self.steps)
                return ControlReference(
                    p, v, a, frozenset({self.stance_leg}), targets, np.zeros(3), self.arm_targets(com, feet),
                    toe_off=toe_off, toe_off_shift=shift,
                )
        # flight: the CoM is ballistic whatever the controller does
        grav = np.array([0.0, 0.0, -gs.g])
        targets = {leg: traj.at(t, com, com_velocity, grav) for leg, traj in self.swing.items()}
        return ControlReference(
            com.copy(), com_velocity.copy(), grav, frozenset(), targets, np.zeros(3), self.arm_targets(com, feet)
        )

    def _touchdown(self, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> None:
        leg = self.next_leg
        if self._label == "run":
            self.placement.update_speed(float(vel[0]))  # type: ignore[union-attr]
        foot_ground = foot.copy()
        foot_ground[2] = self.placement.ground_height  # type: ignore[union-attr]
        self.stance_ref = self.planner.stance(self._label, t, com, vel, foot_ground)
        self.phase = "stance"
        self.stance_leg = leg
        self.t_phase = t
        self._no_contact_since = None
        pl = self.current_placement
        self._td_record = {
            "leg": leg,
            "label": self._label,
            "touchdown_time": t,
            "planned_touchdown_time": float(pl.touchdown_time) if pl is not None else np.nan,
            "foot": tuple(float(x) for x in foot_ground),
            "planned": tuple(float(x) for x in (pl.foot if pl is not None else foot_ground)),
            "touchdown_com": tuple(float(x) for x in com),
            "touchdown_velocity": tuple(float(x) for x in vel),
            "tof_error": tuple(float(x) for x in (pl.tof_error if pl is not None else np.full(3, np.nan))),
        }
        self.events.append((f"touchdown_{leg}", t))

    def _liftoff(self, t: float, com: np.ndarray, vel: np.ndarray, feet: Mapping[str, np.ndarray]) -> None:
        leg = self.stance_leg
        assert leg is not None
        gs = self.gait
        assert self.stance_ref is not None
        _, v_ref, _ = self.stance_ref.at(self.stance_ref.duration)
        self.steps.append(
            StepRecord(
                liftoff_time=t,
                liftoff_com=tuple(float(x) for x in com),  # type: ignore[arg-type]
                liftoff_velocity=tuple(float(x) for x in vel),  # type: ignore[arg-type]
                reference_liftoff_velocity=tuple(float(x) for x in v_ref),  # type: ignore[arg-type]
                **self._td_record,  # type: ignore[arg-type]
            )
        )
        self.events.append((f"liftoff_{leg}", t))
        self.phase = "flight"
        self.t_phase = t
        self.next_leg = other(leg)
        finished = self._label
        self.planner.steer(len(self.steps), self.next_leg, com, vel)
        self._label = self.planner.next_label(len(self.steps))
        if finished == "landing":
            self._aim_at_measured_speed(float(vel[0]))
        elif finished == "run" and not self._holding_approach_speed():
            target = self.placement.speed_target  # type: ignore[union-attr]
            if target is not None:
                self._ramp_speed_target(target)
        pl = self._plan(t, com, vel)
        self.current_placement = pl
        lo = np.asarray(feet[leg], float)
        ground = self.placement.ground_height + self.settings.touchdown_clearance  # type: ignore[union-attr]
        s = self.settings
        if finished == "thrust":
            # The jump's long flight: the thrust leg swings on the running schedule (it is
            # still 0.7-0.8 m behind the CoM as the landing foot strikes) and ends its swing
            # high, clear of the far edge. Brought forward under the body by the landing
            # instead (a long jumper's knee drive), it pitched the body forward in the flight
            # (angular momentum is conserved): landing liftoff at 44 deg, 0 of 32 jittered
            # run-jump-runs completed against 15 of 32.
            self.swing[leg] = SwingTrajectory(
                (lo - com)[:2], -vel[:2], float(lo[2]), t, self.nominal_touchdown_rel(leg)[:2], np.zeros(2),
                pl.touchdown_time + gs.step_time, ground + s.jump_tuck_height, apex_z=ground + s.swing_height,
                descent_speed=0.0, pitch_start=s.liftoff_pitch,
            )
        else:
            self.swing[leg] = SwingTrajectory(
                (lo - com)[:2], -vel[:2], float(lo[2]), t, self.nominal_touchdown_rel(leg)[:2], self._end_velocity(vel),
                pl.touchdown_time + gs.step_time, ground, apex_z=ground + s.swing_height,
                descent_speed=s.descent_speed, pitch_start=s.liftoff_pitch,
            )
        self.swing[self.next_leg].retarget(t, pl.foot - pl.com, pl.touchdown_time, self._end_velocity(vel))
        self.swing[self.next_leg].ground = self.placement.ground_height + s.clearance(self._label)  # type: ignore[union-attr]
        # The thrust leg's swing through the jump's flight ends hovering at its tuck height
        # (descent speed 0). Now that it swings to a touchdown, it must come down as a running
        # foot does, and go on below the ground if late. With the tuck's 0 its sole met the
        # ground with no speed, and the target then stayed on the ground: the first running
        # touchdown after the landing came 15-31 ms late in jumps that completed, and 76-87 ms
        # late in the four traced ones that fell two steps after the landing.
        self.swing[self.next_leg].descent_speed = s.descent_speed


__all__ = [
    "aimed_at_apex",
    "apex_correction",
    "half_sine_push",
    "JumpPlanner",
    "PlanStep",
    "GaitSpec",
    "FootPlacement",
    "Placement",
    "RunnerSettings",
    "RunningStateMachine",
    "SampledStance",
    "SlipRunPlanner",
    "SlipStanceReference",
    "StanceReference",
    "StepPlanner",
    "StepRecord",
    "SwingTrajectory",
    "energy_matched_stance",
    "slip_stance",
    "ballistic",
    "predicted_apex",
    "time_to_height",
    "other",
]
