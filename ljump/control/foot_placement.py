"""Ballistic flight prediction and the step-to-step foot placement (:class:`FootPlacement`): the
predicted apex's error to the gait's TOF through the return map's dead-beat gain, then eq. (12).

Pure NumPy (DESIGN §2 import rule). Units SI, world frame, x forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ljump.control.gait_spec import GRAVITY, GaitSpec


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
        apex_offset: the flight's apex aim above the gait's TOF height [m] (a stride trim,
            :class:`~ljump.control.runup.RunUp`): the apex error is taken against the aim,
            so the placement does not undo it. Set by the running state machine at each
            touchdown from the stance planner's aim.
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
    apex_offset: float = 0.0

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
                float(apex_position[2]) - (gs.tof_height + self.ground_height + self.apex_offset),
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
