"""Numeric simulation of one running step with the adaptive high-accuracy integrator.

A step starts from a flight state, falls ballistically (closed form) to touchdown, runs the
stance of the chosen template with :func:`ljump.integrate.simulate_stance` (stiff Radau, tight
tolerances, liftoff event) and ends at liftoff. This is the reference against which every NLP
optimum is checked, and the source of the dense CoM plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ljump.templates.params import ModelParams

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class StepParameters:
    """The five step parameters of Table III: theta, phi [rad], l_td [m], k_s [N/m], b_a [m/rad]."""

    theta: float
    phi: float
    l_td: float
    k_s: float
    b_a: float = 0.0

    def as_array(self) -> FloatArray:
        return np.array([self.theta, self.phi, self.l_td, self.k_s, self.b_a])


@dataclass(frozen=True)
class SimulatedStep:
    """A re-simulated step (world frame).

    t: stance time from touchdown [s]; com_position / com_velocity (n x 3); grf (n x 3) [N];
    spring_force, spring_grf_z [N], leg_length [m] (n,); flight_time: start -> touchdown [s];
    x: the template's stance states on ``t`` (n x nx, foot-relative); stance_parameters: the
    stance Function's parameters the step ran with (its ``p``: stiffness, rest length, ...).
    """

    model: str
    params: StepParameters
    start_position: FloatArray
    start_velocity: FloatArray
    flight_time: float
    foot_position: FloatArray
    touchdown_position: FloatArray
    touchdown_velocity: FloatArray
    t: FloatArray
    com_position: FloatArray
    com_velocity: FloatArray
    grf: FloatArray
    spring_force: FloatArray
    spring_grf_z: FloatArray
    leg_length: FloatArray
    stance_time: float
    liftoff_position: FloatArray
    liftoff_velocity: FloatArray
    n_steps: int
    x: FloatArray
    stance_parameters: FloatArray = field(default_factory=lambda: np.zeros(0))

    def state_at(self, fraction: float) -> FloatArray:
        """Stance state at ``fraction`` in [0, 1] of the stance time (linear interpolation)."""
        tq = float(np.clip(fraction, 0.0, 1.0)) * self.stance_time
        return np.array([np.interp(tq, self.t, self.x[:, i]) for i in range(self.x.shape[1])])

    @property
    def peak_vertical_grf_total(self) -> float:
        return float(np.max(self.grf[:, 2]))

    @property
    def peak_vertical_grf_spring(self) -> float:
        return float(np.max(self.spring_grf_z))

    @property
    def min_com_height(self) -> float:
        return float(np.min(self.com_position[:, 2]))

    @property
    def liftoff_leg_length(self) -> float:
        return float(self.leg_length[-1])

    @property
    def touchdown_leg_length(self) -> float:
        return float(self.leg_length[0])


@lru_cache(maxsize=8)
def stance_function(model: str, params: ModelParams) -> Any:
    """The (cached) CasADi stance Function of a template model."""
    if model == "slip3d":
        from ljump.templates.slip3d import slip3d_stance

        return slip3d_stance(params)
    if model == "leg_extension":
        from ljump.templates.leg_extension import leg_extension_stance

        return leg_extension_stance(params)
    from ljump.templates.long_jump import long_jump_stance

    return long_jump_stance(params)


def simulate_step(model: str, start_position: Any, start_velocity: Any, step: StepParameters,
                  p_hip: Any, params: ModelParams, *, leg_twist: str = "min_rotation",
                  m2_touchdown_velocity: str = "com", rtol: float = 1e-10,
                  atol: float = 1e-12, t_max: float = 1.5, method: str = "Radau") -> SimulatedStep:
    """Flight from ``start_*`` to touchdown, then the stance until liftoff, adaptively.

    ``method``: scipy's integrator for the stance (:func:`ljump.integrate.simulate_stance`).
    Radau's short steps are the samples a jump plan interpolates (docs/performance.md, "The
    integrators"); ``"DOP853"`` reaches the same liftoff in a fifth to a tenth of the time.

    Raises :class:`~ljump.errors.InfeasibleError` if the CoM never reaches the touchdown height
    or the stance never lifts off within ``t_max`` [s].
    """
    from ljump.errors import InfeasibleError
    from ljump.integrate import simulate_stance
    from ljump.templates.touchdown import (stance_parameters, stance_to_world, tof_to_touchdown,
                                           touchdown_state)

    p0 = np.asarray(start_position, dtype=float).reshape(3)
    v0 = np.asarray(start_velocity, dtype=float).reshape(3)
    hip = np.asarray(p_hip, dtype=float).reshape(3)
    td = tof_to_touchdown(p0, v0, step.theta, step.phi, step.l_td, hip, params.g)
    p_f = np.asarray(td["p_f"], dtype=float)
    x0, geom = touchdown_state(model, td["p_c"], td["v_c"], p_f, params, leg_twist=leg_twist,
                               m2_touchdown_velocity=m2_touchdown_velocity)
    p_stance = np.asarray(stance_parameters(model, geom, step.k_s, step.b_a), dtype=float)
    fn = stance_function(model, params)
    sim = simulate_stance(fn, np.asarray(x0, dtype=float), p_stance, t_max=t_max, rtol=rtol,
                          atol=atol, liftoff=True, dense=True, method=method)
    if sim.t_liftoff is None or not np.isfinite(sim.t_liftoff):
        raise InfeasibleError(f"{model} stance did not lift off within {t_max} s")
    out = sim.outputs
    com_rel = np.asarray(out["com_position"], dtype=float)
    com_pos = com_rel + p_f
    p_lo, v_lo = stance_to_world(model, sim.x_liftoff, p_f, params)
    return SimulatedStep(
        model=model, params=step, start_position=p0, start_velocity=v0,
        flight_time=float(td["t_flight"]), foot_position=p_f,
        touchdown_position=np.asarray(td["p_c"], dtype=float),
        touchdown_velocity=np.asarray(td["v_c"], dtype=float),
        t=np.asarray(sim.t, dtype=float), com_position=com_pos,
        com_velocity=np.asarray(out["com_velocity"], dtype=float),
        grf=np.asarray(out["grf"], dtype=float),
        spring_force=np.asarray(out["spring_force"], dtype=float).reshape(-1),
        spring_grf_z=np.asarray(out["spring_grf_z"], dtype=float).reshape(-1),
        leg_length=np.asarray(out["leg_length"], dtype=float).reshape(-1),
        stance_time=float(sim.t_liftoff), liftoff_position=np.asarray(p_lo, dtype=float),
        liftoff_velocity=np.asarray(v_lo, dtype=float), n_steps=int(sim.n_steps),
        x=np.asarray(sim.x, dtype=float), stance_parameters=p_stance)
