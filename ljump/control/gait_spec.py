"""The running gait as the controller sees it: :class:`GaitSpec` (the periodic 3D-SLIP
gait's TOF state, angles, return-map gain and the robot's CoM offset) and the legs' names.

Pure NumPy (DESIGN §2 import rule). Units SI, world frame, x forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ljump.errors import ConfigError


GRAVITY = 9.81  # [m/s²]
LEGS: tuple[str, str] = ("right", "left")
MIRROR_Y = np.array([1.0, -1.0, 1.0])  # multiplies a world vector into its left-right mirror
MIRROR_Y.setflags(write=False)


def other(leg: str) -> str:
    """The other leg."""
    return "left" if leg == "right" else "right"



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
