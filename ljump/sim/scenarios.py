"""Demonstration scenarios for the whole-body controller: stand, squat, bounce.

Each scenario is a small state machine that gives the controller a
:class:`~ljump.control.controller.ControlReference` every tick from the time, the measured state
and the foot contact flags. The registry :data:`SCENARIOS` feeds the CLI's choices.

- ``stand``: hold the CoM over the middle of the feet (5 s).
- ``squat``: CoM height follows a 1 Hz sinusoid of 5 cm amplitude.
- ``bounce``: in-place two-legged hopping on a vertical spring-mass (1-D SLIP) orbit with flight
  phases: stance while the CoM is below the touchdown height, ballistic above it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from ljump.control.controller import ControlReference, FootTarget
from ljump.control.state import RobotState
from ljump.errors import ConfigError
from ljump.sim.bridge import FEET
from ljump.sim.model import standing_qpos

GRAVITY = 9.81  # [m/s²]
BOTH = frozenset({"left", "right"})
NOMINAL_KNEE = 0.8  # knee flexion of the standing posture [rad]: room to go up and down
NOMINAL_ELBOW = -0.3  # [rad] off the elbow's straight-arm limit (0), which the QP avoids


def nominal_qpos(model: mujoco.MjModel) -> np.ndarray:
    """Standing posture of all scenarios: knees bent, elbows slightly bent, soles on z = 0."""
    qpos = standing_qpos(model, knee=NOMINAL_KNEE)
    for side in ("right", "left"):
        qpos[model.joint(f"{side}_elbow").qposadr[0]] = NOMINAL_ELBOW
    return qpos


def min_jerk(t: float, duration: float, start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk blend from ``start`` to ``end`` over ``duration``: (position, velocity, acc)."""
    s = float(np.clip(t / duration, 0.0, 1.0))
    d = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    pos = start + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    if t <= 0.0 or t >= duration:
        return pos, np.zeros_like(d), np.zeros_like(d)
    vel = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    acc = d * (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    return pos, vel, acc


def quintic_decay(tau: float, duration: float, e0: float, de0: float) -> tuple[float, float, float]:
    """Quintic from ``(e0, ė0, 0)`` at ``tau = 0`` to ``(0, 0, 0)`` at ``duration``: (e, ė, ë).

    Used to fold the touchdown state error (impact losses the template does not model) back
    into the reference orbit smoothly instead of asking the PD to jump.
    """
    if tau >= duration:
        return 0.0, 0.0, 0.0
    T = duration
    a3 = -(10.0 * e0 + 6.0 * de0 * T) / T**3
    a4 = (15.0 * e0 + 8.0 * de0 * T) / T**4
    a5 = -(6.0 * e0 + 3.0 * de0 * T) / T**5
    e = e0 + de0 * tau + a3 * tau**3 + a4 * tau**4 + a5 * tau**5
    de = de0 + 3 * a3 * tau**2 + 4 * a4 * tau**3 + 5 * a5 * tau**4
    dde = 6 * a3 * tau + 12 * a4 * tau**2 + 20 * a5 * tau**3
    return e, de, dde


def soft_landing_clearance(c: float, dc: float, ddc: float, d: float) -> tuple[float, float, float]:
    """Foot clearance for a CoM ``c`` [m] above touchdown height: ``h = c² / (c + d)``.

    ``h ≈ c - d`` high in the flight and ``h → 0`` with ``dh/dc → 0`` as ``c → 0``: the foot
    arrives when the CoM reaches touchdown height but with almost no speed, which cuts the
    passive impact. Returns ``(h, ḣ, ḧ)`` from ``(c, ċ, c̈)``; ``h = 0`` for ``c <= 0``.
    """
    if c <= 0.0 or d <= 0.0:
        return max(c, 0.0), (dc if c > 0.0 else 0.0), (ddc if c > 0.0 else 0.0)
    s = c + d
    h = c * c / s
    dh_dc = (c * c + 2.0 * c * d) / (s * s)
    d2h_dc2 = 2.0 * d * d / s**3
    return h, dh_dc * dc, dh_dc * ddc + d2h_dc2 * dc * dc


class _Standing:
    """Shared start: settle the CoM from where it is to above the middle of the soles."""

    name = "stand"
    duration = 5.0
    settle_time = 1.0  # [s] blend of the CoM to the support centre

    def __init__(self) -> None:
        self.com0 = np.zeros(3)
        self.com_stand = np.zeros(3)
        self.foot0: dict[str, np.ndarray] = {}

    def initial_qpos(self, model: mujoco.MjModel) -> np.ndarray:
        return nominal_qpos(model)

    def start(self, state: RobotState) -> None:
        self.com0 = state.com.copy()
        self.foot0 = {side: state.frame(frame).position.copy() for side, frame in FEET.items()}
        centre = np.mean(list(self.foot0.values()), axis=0)
        self.com_stand = np.array([centre[0], centre[1], self.com0[2]])

    def settle(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return min_jerk(t, self.settle_time, self.com0, self.com_stand)


class Stand(_Standing):
    """Stand still with the CoM above the centre of the support polygon."""

    def __init__(self, duration: float = 5.0) -> None:
        super().__init__()
        self.duration = duration

    def reference(self, t: float, state: RobotState, touching: Mapping[str, bool]) -> ControlReference:
        p, v, a = self.settle(t)
        return ControlReference(p, v, a, BOTH)


class Squat(_Standing):
    """CoM height z_stand + amplitude sin(2 pi f (t - t0)) after the settle phase."""

    name = "squat"

    def __init__(self, amplitude: float = 0.05, frequency: float = 1.0, duration: float = 5.0) -> None:
        super().__init__()
        if not 0.0 < amplitude <= 0.1:
            raise ConfigError(f"squat amplitude must be in (0, 0.1] m, got {amplitude}")
        self.amplitude = amplitude
        self.frequency = frequency
        self.duration = duration

    def reference(self, t: float, state: RobotState, touching: Mapping[str, bool]) -> ControlReference:
        p, v, a = self.settle(t)
        if t > self.settle_time:
            w = 2.0 * np.pi * self.frequency
            tau = t - self.settle_time
            # Ramp the amplitude in over the first period so the reference starts smoothly.
            ramp = min(tau * self.frequency, 1.0)
            dramp = self.frequency if tau * self.frequency < 1.0 else 0.0
            s, c = np.sin(w * tau), np.cos(w * tau)
            p = p + np.array([0.0, 0.0, self.amplitude * ramp * s])
            v = v + np.array([0.0, 0.0, self.amplitude * (dramp * s + ramp * w * c)])
            a = a + np.array([0.0, 0.0, self.amplitude * (2 * dramp * w * c - ramp * w * w * s)])
        return ControlReference(p, v, a, BOTH)


@dataclass(frozen=True)
class VerticalSlip:
    """Periodic orbit of a 1-D spring-mass hopper (vertical SLIP).

    Below the touchdown height ``z_td`` the leg spring acts: ``z̈ = w² (z_td - z) - g``; above
    it the mass is ballistic. With ``z_eq = z_td - g/w²`` the stance solution is
    ``z = z_eq + A cos(phi)``, ``phi`` growing at rate ``w`` from ``phi_td`` to ``2 pi - phi_td``.

    Attributes:
        z_td: touchdown (= liftoff) CoM height [m].
        flight_height: apex above z_td [m].
        omega: natural frequency of the stance spring sqrt(k/m) [rad/s].
    """

    z_td: float
    flight_height: float
    omega: float

    @property
    def v_td(self) -> float:
        """Speed at touchdown/liftoff [m/s]."""
        return float(np.sqrt(2.0 * GRAVITY * self.flight_height))

    @property
    def amplitude(self) -> float:
        """Stance oscillation amplitude A [m]."""
        return float(np.hypot(GRAVITY / self.omega**2, self.v_td / self.omega))

    @property
    def z_eq(self) -> float:
        return self.z_td - GRAVITY / self.omega**2

    @property
    def phi_td(self) -> float:
        """Stance phase at touchdown [rad] (bottom of stance at pi)."""
        return float(np.arccos((self.z_td - self.z_eq) / self.amplitude))

    @property
    def stance_time(self) -> float:
        return 2.0 * (np.pi - self.phi_td) / self.omega

    @property
    def flight_time(self) -> float:
        return 2.0 * self.v_td / GRAVITY

    @property
    def z_bottom(self) -> float:
        return self.z_eq - self.amplitude

    @property
    def apex(self) -> float:
        return self.z_td + self.flight_height

    @property
    def peak_force_per_mass(self) -> float:
        """Peak stance acceleration + g = peak GRF / m [m/s²]."""
        return GRAVITY + self.omega**2 * self.amplitude

    def stance(self, phi: float) -> tuple[float, float, float]:
        """(z, ż, z̈) at stance phase ``phi``."""
        a, w = self.amplitude, self.omega
        return self.z_eq + a * np.cos(phi), -a * w * np.sin(phi), -a * w * w * np.cos(phi)

    def flight(self, tau: float) -> tuple[float, float, float]:
        """(z, ż, z̈) at time ``tau`` after liftoff (ballistic, continued past touchdown)."""
        return self.z_td + self.v_td * tau - 0.5 * GRAVITY * tau**2, self.v_td - GRAVITY * tau, -GRAVITY


class Bounce(_Standing):
    """In-place two-legged bouncing on a :class:`VerticalSlip` orbit.

    Phases: ``settle`` (CoM over the feet), ``crouch`` (min-jerk down to the orbit's bottom),
    ``stance``/``flight`` alternating for ``bounces`` flights, then ``recover`` (after the last
    landing: through the stance bottom, then min-jerk back to the standing height).

    The reference clock is re-synchronised at every measured touchdown (a contact-triggered
    state machine, as on a real robot): the flight reference continues ballistically until the
    feet report contact, and the stance reference starts at the orbit's touchdown phase then,
    plus a quintic (:func:`quintic_decay`) that absorbs the measured touchdown error — the
    impact takes ~0.08 m/s off the CoM, which the template does not model — over half a stance.
    In flight the soles stay under the hips (at their standing x, y) and rise with the CoM so that
    they reach the ground when the CoM is back at the touchdown height.
    """

    name = "bounce"
    crouch_time = 0.8

    def __init__(
        self,
        bounces: int = 5,
        *,
        td_above_stand: float = 0.02,
        flight_height: float = 0.04,
        omega: float = 20.0,
        landing_softening: float = 0.02,
        duration: float | None = None,
    ) -> None:
        super().__init__()
        if bounces < 1:
            raise ConfigError(f"bounces must be >= 1, got {bounces}")
        self.bounces = bounces
        self.td_above_stand = td_above_stand
        self.flight_height = flight_height
        self.omega = omega
        self.landing_softening = landing_softening  # d of soft_landing_clearance [m]
        self.orbit = VerticalSlip(1.0, flight_height, omega)  # re-anchored in start()
        cycle = self.orbit.stance_time + self.orbit.flight_time
        self.duration = (
            duration
            if duration is not None
            else self.settle_time + self.crouch_time + bounces * cycle + 2.0
        )
        self.phase = "settle"
        self._t0 = 0.0
        self._flights = 0
        self._bottom = np.zeros(3)
        self.events: list[tuple[str, float]] = []
        self._td_error = (0.0, 0.0)
        self.touchdown_errors: list[tuple[float, float]] = []  # (dz [m], dż [m/s]) per landing

    def start(self, state: RobotState) -> None:
        super().start(state)
        self.orbit = VerticalSlip(self.com_stand[2] + self.td_above_stand, self.flight_height, self.omega)
        self._bottom = np.array([self.com_stand[0], self.com_stand[1], self.orbit.z_bottom])

    def _xy(self, z: float, vz: float, az: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = self.com_stand
        return np.array([c[0], c[1], z]), np.array([0.0, 0.0, vz]), np.array([0.0, 0.0, az])

    def _landing_error(self, state: RobotState) -> None:
        """Measured minus orbit CoM height and speed at touchdown (after the impact)."""
        z, dz, _ = self.orbit.stance(self.orbit.phi_td)
        self._td_error = (float(state.com[2] - z), float(state.com_velocity[2] - dz))
        self.touchdown_errors.append(self._td_error)

    def _stance_ref(self, phi: float, tau: float) -> tuple[float, float, float]:
        """Orbit + a quintic that removes the touchdown error over half the stance."""
        z, dz, ddz = self.orbit.stance(phi)
        e, de, dde = quintic_decay(tau, 0.5 * self.orbit.stance_time, *self._td_error)
        return z + e, dz + de, ddz + dde

    def _enter(self, phase: str, t: float) -> None:
        self.phase = phase
        self._t0 = t
        self.events.append((phase, t))

    def reference(self, t: float, state: RobotState, touching: Mapping[str, bool]) -> ControlReference:
        orbit = self.orbit
        if self.phase == "settle":
            if t >= self.settle_time:
                self._enter("crouch", t)
            else:
                p, v, a = self.settle(t)
                return ControlReference(p, v, a, BOTH)
        if self.phase == "crouch":
            if t - self._t0 >= self.crouch_time:
                self._enter("stance", t)
                self._phi0 = np.pi  # start the orbit at its bottom, at rest
                self._td_error = (0.0, 0.0)
            else:
                p, v, a = min_jerk(t - self._t0, self.crouch_time, self.com_stand, self._bottom)
                return ControlReference(p, v, a, BOTH)
        if self.phase == "stance":
            phi = self._phi0 + orbit.omega * (t - self._t0)
            if phi >= 2.0 * np.pi - orbit.phi_td:
                self._flights += 1
                self._enter("flight", t)
            else:
                return ControlReference(*self._xy(*self._stance_ref(phi, t - self._t0)), BOTH)
        if self.phase == "flight":
            tau = t - self._t0
            landed = any(touching.values()) and tau > 0.5 * orbit.flight_time
            if landed or tau > orbit.flight_time + 0.15:
                self._landing_error(state)
                if self._flights >= self.bounces:
                    self._enter("recover", t)
                else:
                    self._enter("stance", t)
                    self._phi0 = orbit.phi_td
                    return ControlReference(*self._xy(*self._stance_ref(self._phi0, 0.0)), BOTH)
            else:
                z, vz, az = orbit.flight(tau)
                # Soles follow the CoM so that they reach the ground when the CoM is back at
                # the touchdown height (the legs land in the liftoff posture), slowing down in
                # the last centimetre so the foot does not strike the ground at CoM speed.
                h, dh, ddh = soft_landing_clearance(
                    state.com[2] - orbit.z_td, state.com_velocity[2], -GRAVITY, self.landing_softening
                )
                feet = {
                    side: FootTarget(
                        np.array([p0[0], p0[1], p0[2] + h]),
                        velocity=np.r_[0.0, 0.0, dh, np.zeros(3)],
                        acceleration=np.r_[0.0, 0.0, ddh, np.zeros(3)],
                    )
                    for side, p0 in self.foot0.items()
                }
                return ControlReference(*self._xy(z, vz, az), frozenset(), feet)
        # recover: finish the landing stance down to the bottom, then stand up
        tau = t - self._t0
        t_bottom = (np.pi - orbit.phi_td) / orbit.omega
        if tau < t_bottom:  # the correction has vanished by the bottom (same half stance)
            return ControlReference(*self._xy(*self._stance_ref(orbit.phi_td + orbit.omega * tau, tau)), BOTH)
        p, v, a = min_jerk(tau - t_bottom, 1.0, self._bottom, self.com_stand)
        return ControlReference(p, v, a, BOTH)


SCENARIOS: dict[str, Callable[..., object]] = {"stand": Stand, "squat": Squat, "bounce": Bounce}
"""Scenario registry: name -> factory (the CLI's ``--scenario`` choices)."""


def make_scenario(name: str, duration: float | None = None) -> Stand | Squat | Bounce:
    """Build scenario ``name``; raises :class:`ConfigError` listing the choices if unknown."""
    if name not in SCENARIOS:
        raise ConfigError(f"scenario {name!r} unknown; choose from {sorted(SCENARIOS)}")
    factory = SCENARIOS[name]
    return factory() if duration is None else factory(duration=duration)  # type: ignore[return-value]
