"""Built-in named terms of the thrust and landing steps (paper Table III, Section III-B).

Each function adds terms to a :class:`~ljump.jump.step.StepProblem` through the public
``add_constraint`` / ``add_objective`` verbs, exactly as a user would.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from ljump.errors import ConfigError
from ljump.jump.step import Quantities, StepProblem

#: signal bounded by the vertical-GRF limit, per ``grf_limit`` (DESIGN section 5).
GRF_SIGNALS = {
    "spring": lambda q: q.spring_grf_z,
    "total": lambda q: q.grf[2],
}


def add_stance_terms(problem: StepProblem, *, max_vertical_grf: float, grf_limit: str,
                     min_com_height: float) -> None:
    """Terms shared by both steps: the liftoff event, f_s >= 0, the vertical GRF bound and the
    minimum CoM height over the stance."""
    if grf_limit not in GRF_SIGNALS:
        raise ConfigError(f"thrust.grf_limit={grf_limit!r} is not allowed: one of "
                          f"{', '.join(map(repr, GRF_SIGNALS))}")
    # Liftoff: the spring is back at rest length. Pulling springs are not allowed (f_s >= 0);
    # f_s is identically zero at touchdown and fixed by the liftoff term at the end, so only
    # interior points carry the inequality (no degenerate duplicate rows).
    problem.add_constraint("liftoff_spring_force", lambda q: q.spring_force, at="liftoff",
                           lower=0.0, upper=0.0, scale=1e3)
    problem.add_constraint("spring_force_nonnegative", lambda q: q.spring_force, at="path",
                           lower=0.0, scale=1e3, interior_only=True)
    problem.add_constraint("max_vertical_grf", GRF_SIGNALS[grf_limit], at="path",
                           upper=max_vertical_grf, scale=1e3)
    problem.add_constraint("min_com_height", lambda q: q.com_position[2], at="path",
                           lower=min_com_height)


def add_thrust_terms(problem: StepProblem, thrust: Any, touchdown_span: float) -> None:
    """Table III constraints and the span objective of the thrust step.

    ``thrust`` is a :class:`ljump.config.ThrustConfig`; ``touchdown_span`` [m] the gait's
    (fixed, as in the paper) CoM-to-foot distance at the next touchdown.
    """
    add_stance_terms(problem, max_vertical_grf=thrust.max_vertical_grf,
                     grf_limit=thrust.grf_limit, min_com_height=thrust.min_com_height)
    problem.add_constraint("liftoff_leg_length", lambda q: q.leg_length, at="liftoff",
                           upper=thrust.max_liftoff_leg_length)
    # Not in Table III, but a "jump" whose CoM falls at takeoff has no flight apex: with a
    # very low force bound the NLP would otherwise return such a stumble as its optimum.
    add_rising_liftoff(problem)
    problem.add_constraint("liftoff_lateral_velocity", lambda q: q.com_velocity[1], at="liftoff",
                           lower=thrust.liftoff_lateral_velocity,
                           upper=thrust.liftoff_lateral_velocity)
    lo = -math.inf if thrust.min_takeoff_angle is None else thrust.min_takeoff_angle
    hi = math.inf if thrust.max_takeoff_angle is None else thrust.max_takeoff_angle
    if math.isfinite(lo) or math.isfinite(hi):
        problem.add_constraint("takeoff_angle", takeoff_angle, at="liftoff", lower=lo, upper=hi)
    if thrust.objective == "takeoff_speed":
        problem.add_objective("takeoff_speed", lambda q: ca.norm_2(q.com_velocity),
                              at="liftoff", sense="max")
        return
    problem.add_objective("span", lambda q: thrust_span(q, problem, touchdown_span),
                          at="liftoff", sense="max")


def add_rising_liftoff(problem: StepProblem) -> None:
    """The CoM rises at liftoff (v_z >= 0), so the flight has a top after the step."""
    problem.add_constraint("liftoff_vertical_velocity", lambda q: q.com_velocity[2],
                           at="liftoff", lower=0.0)


def takeoff_angle(q: Quantities) -> Any:
    """Angle of the CoM velocity above the horizontal at liftoff, gamma_LO [rad]."""
    v = q.com_velocity
    return ca.atan2(v[2], ca.sqrt(v[0] ** 2 + v[1] ** 2))


def thrust_span(q: Quantities, problem: StepProblem, touchdown_span: float) -> Any:
    """Fig. 4 span estimate of the thrust stage [m]: takeoff + flight + touchdown span."""
    from ljump.templates.flight import time_to_height

    p, v = q.com_position, q.com_velocity
    takeoff = p[0] - q.foot_position[0]
    t_flight = time_to_height(p[2], v[2], problem.spec.flight_end_height, problem.params.g)
    return takeoff + v[0] * t_flight + touchdown_span


#: typical size of each step parameter, for the landing regularization [rad, rad, m, N/m, m/rad]
STEP_PARAMETER_SCALES = {"theta": 0.1, "phi": 0.1, "l_td": 0.05, "k_s": 5e3, "b_a": 0.1}


def add_landing_terms(problem: StepProblem, landing: Any, grf_limit: str,
                      target_height: float, target_velocity: Any,
                      gait_step: Any = None) -> None:
    """Section III-B: same stance terms, |p_c - p_f| >= 0.85 m at touchdown, and the squared
    error between the next top of flight and the gait's TOF state as the objective.

    Six variables meet three targets (TOF height, v_x, v_y), so the paper's least-squares
    optimum is a whole manifold of exact returns, and IPOPT may pick an odd one (a near-vertical
    leg, a long lift-off leg). ``landing.return_mode = "exact"`` makes the return three
    equality constraints and picks the step closest to ``gait_step`` (a
    :class:`~ljump.jump.simulate.StepParameters`, the gait's own step for this leg).
    """
    add_stance_terms(problem, max_vertical_grf=landing.max_vertical_grf, grf_limit=grf_limit,
                     min_com_height=landing.min_com_height)
    problem.add_constraint("touchdown_leg_length", lambda q: q.leg_length, at="touchdown",
                           lower=landing.min_touchdown_leg_length)
    if landing.max_liftoff_leg_length is not None:
        problem.add_constraint("liftoff_leg_length", lambda q: q.leg_length, at="liftoff",
                               upper=landing.max_liftoff_leg_length)
    # The next TOF must come after liftoff (rising CoM), or "apex" would be in the past.
    add_rising_liftoff(problem)
    target_v = ca.DM([float(target_velocity[0]), float(target_velocity[1])])

    def tof_error(q: Quantities) -> Any:
        z_apex, v_h = next_tof(q, problem.params.g)
        dz = z_apex - target_height
        dv = v_h - target_v
        return landing.position_weight * dz ** 2 + landing.velocity_weight * ca.sumsqr(dv)

    if landing.return_mode == "least_squares" or gait_step is None:
        problem.add_objective("tof_error", tof_error, at="liftoff", sense="min")
        return
    problem.add_constraint("tof_height", lambda q: next_tof(q, problem.params.g)[0],
                           at="liftoff", lower=target_height, upper=target_height)
    problem.add_constraint("tof_forward_velocity", lambda q: q.com_velocity[0], at="liftoff",
                           lower=float(target_velocity[0]), upper=float(target_velocity[0]))
    problem.add_constraint("tof_lateral_velocity", lambda q: q.com_velocity[1], at="liftoff",
                           lower=float(target_velocity[1]), upper=float(target_velocity[1]))

    def regularization(q: Quantities) -> Any:
        return sum(((q[n] - getattr(gait_step, n)) / s) ** 2
                   for n, s in STEP_PARAMETER_SCALES.items())

    problem.add_objective("step_regularization", regularization, at="liftoff", sense="min")


def next_tof(q: Quantities, g: float) -> tuple[Any, Any]:
    """CoM height [m] and horizontal velocity [m/s] (2) at the top of flight after liftoff."""
    p, v = q.com_position, q.com_velocity
    return p[2] + v[2] ** 2 / (2 * g), v[0:2]
