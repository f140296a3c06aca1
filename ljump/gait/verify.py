"""Adaptive re-simulation of one 3D-SLIP running step, TOF -> next TOF.

This is the reference against which the discretized gait is checked and polished: closed-form
flights, and the stance integrated by :func:`ljump.integrate.simulate_stance` with its liftoff
event f_s = 0. The point-mass 3D-SLIP is not stiff, so the default is the explicit adaptive
DOP853 at rtol 1e-12 (liftoff state within ~2e-13 of an rtol-1e-13 run, ~20 ms per stance);
Radau at rtol 1e-11 agrees to ~2e-12 but takes ~20x longer (it is what the stiff Long Jump
model needs, and what the gait tests use as an independent check). Numeric only.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ljump.errors import InfeasibleError
from ljump.integrate import StanceSimulation, peak_output, simulate_stance
from ljump.templates.params import ModelParams
from ljump.templates.slip3d import slip3d_stance
from ljump.templates.touchdown import tof_to_touchdown, touchdown_state


@lru_cache(maxsize=8)
def cached_slip3d(params: ModelParams) -> ca.Function:
    """The 3D-SLIP stance Function for ``params`` (built once per parameter set)."""
    return slip3d_stance(params)


@dataclass(frozen=True)
class StepSimulation:
    """One re-simulated step. World coordinates [m], [m/s]; times [s]; forces [N].

    tof_* is the start, next_tof_* the following top of flight (vz = 0), touchdown_* and
    liftoff_* the CoM at the contact events, foot the stance foot (z = 0), rest_length the
    spring rest length (CoM-to-foot distance at touchdown), t_fall / t_rise the flight times
    TOF -> TD and LO -> next TOF, peak_vertical_grf the maximum vertical GRF in stance,
    min_com_height the lowest CoM height in stance, min_spring_force the smallest leg force
    before liftoff (>= 0 for a single compression), stance the adaptive solution.
    """

    tof_position: np.ndarray
    tof_velocity: np.ndarray
    touchdown_position: np.ndarray
    touchdown_velocity: np.ndarray
    foot: np.ndarray
    rest_length: float
    t_fall: float
    stance_time: float
    liftoff_position: np.ndarray
    liftoff_velocity: np.ndarray
    t_rise: float
    next_tof_position: np.ndarray
    next_tof_velocity: np.ndarray
    peak_vertical_grf: float
    min_com_height: float
    min_spring_force: float
    stance: StanceSimulation


def simulate_step(tof_position: np.ndarray, tof_velocity: np.ndarray, u: np.ndarray,
                  p_hip: np.ndarray, params: ModelParams, *, method: str = "DOP853",
                  rtol: float = 1e-12, atol: float = 1e-14) -> StepSimulation:
    """Re-simulate TOF -> TD -> stance -> LO -> next TOF with the adaptive integrator.

    u = [theta, phi, l_td, k_s] ([rad], [rad], [m], [N/m]); p_hip the CoM-to-hip vector [m];
    method / rtol / atol go to :func:`ljump.integrate.simulate_stance`.
    Raises InfeasibleError if the foot never reaches the ground, the leg never lifts off
    within 1 s, or the CoM leaves the ground moving down (no next top of flight).
    """
    theta, phi, l_td, k_s = (float(v) for v in u)
    td = tof_to_touchdown(np.asarray(tof_position, float), np.asarray(tof_velocity, float),
                          theta, phi, l_td, np.asarray(p_hip, float), params.g)
    x0, geom = touchdown_state("slip3d", td["p_c"], td["v_c"], td["p_f"], params)
    r0 = float(geom["r0"])
    stance = cached_slip3d(params)
    sim = simulate_stance(stance, x0, [k_s, r0], t_max=1.0, rtol=rtol, atol=atol,
                          method=method)
    if sim.t_liftoff is None or sim.x_liftoff is None:
        raise InfeasibleError("3D-SLIP stance never lifts off within 1 s")
    p_f = np.asarray(td["p_f"], float)
    p_lo = sim.x_liftoff[0:3] + p_f
    v_lo = np.array(sim.x_liftoff[3:6], float)
    if v_lo[2] <= 0.0:
        raise InfeasibleError(f"3D-SLIP leaves the ground moving down (vz = {v_lo[2]:.3g} m/s)")
    t_rise = v_lo[2] / params.g
    p_next = p_lo + v_lo * t_rise + 0.5 * np.array([0.0, 0.0, -params.g]) * t_rise**2
    v_next = v_lo + np.array([0.0, 0.0, -params.g]) * t_rise
    _, peak = peak_output(sim, "grf", component=2)
    _, lowest = peak_output(sim, "com_position", component=2, minimum=True)
    return StepSimulation(
        tof_position=np.asarray(tof_position, float), tof_velocity=np.asarray(tof_velocity,
                                                                              float),
        touchdown_position=np.asarray(td["p_c"], float),
        touchdown_velocity=np.asarray(td["v_c"], float), foot=p_f, rest_length=r0,
        t_fall=float(td["t_flight"]), stance_time=float(sim.t_liftoff), liftoff_position=p_lo,
        liftoff_velocity=v_lo, t_rise=float(t_rise), next_tof_position=p_next,
        next_tof_velocity=v_next, peak_vertical_grf=float(peak),
        min_com_height=float(lowest),
        min_spring_force=float(np.min(sim.outputs["spring_force"][1:-1]))
        if sim.x.shape[0] > 2 else 0.0,
        stance=sim)
