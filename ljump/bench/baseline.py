"""The paper's method as a baseline: single shooting + SLSQP with finite-difference gradients.

Wensing & Orin optimize the five step parameters of Table III by simulating the stance with a
standard integrator and handing the result to a gradient-based optimizer. This module does the
same for ljump's thrust step, with the same physics and constraints as the NLP:

- simulation: closed-form flight to touchdown, the stance with an adaptive integrator
  (:func:`ljump.integrate.simulate_stance` with :data:`BASELINE_METHOD`, liftoff event), so the
  stance duration is not a variable but the liftoff event time;
- constraints: peak vertical GRF (the signal chosen by ``thrust.grf_limit``) and minimum CoM
  height from the dense solution (:func:`ljump.integrate.peak_output`), leg length and lateral
  velocity at liftoff, rising CoM at liftoff;
- optimizer: scipy's SLSQP on scaled variables, gradients of objective and constraints by
  forward differences (one simulation per perturbed parameter; objective and constraints of
  one point share that simulation, as any sensible implementation would).
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ljump.errors import LjumpError

#: The baseline's stance integrator: scipy's explicit DOP853. A fair version of the paper's
#: method uses the fastest integrator that resolves its finite differences, and the stance is
#: not stiff at these tolerances (largest Jacobian eigenvalue ~710 1/s on the 6 m/s thrust, so
#: the steps are set by accuracy): at rtol 1e-9 DOP853 reaches the same optimum as Radau (7
#: SLSQP iterations, 43 simulations, span within 1e-10 m) in a fifth of the time
#: (``examples/10_stance_integrators.py --baseline``). Until the thirty-fifth session it was
#: Radau, which made the baseline and ljump's ratio against it 4-5x larger.
BASELINE_METHOD = "DOP853"

FloatArray = NDArray[np.float64]

#: scale of each parameter inside the optimizer [rad, rad, m, N/m, m/rad] (as in the NLP).
PARAMETER_SCALES = np.array([1.0, 1.0, 1.0, 1e4, 0.1])
PARAMETER_NAMES = ("theta", "phi", "l_td", "k_s", "b_a")


@dataclass(frozen=True)
class ShootingPoint:
    """One single-shooting evaluation: span [m] and the constraint values in user units."""

    span: float
    peak_grf: float  # [N], the signal bounded by thrust.grf_limit
    min_com_height: float  # [m]
    liftoff_leg_length: float  # [m]
    liftoff_lateral_velocity: float  # [m/s]
    liftoff_vertical_velocity: float  # [m/s]
    stance_time: float  # [s]
    ok: bool = True


@dataclass(frozen=True)
class BaselineResult:
    """Outcome of :func:`solve_thrust_single_shooting`.

    parameters: the five step parameters (user units); span [m] at the returned point;
    success/message: SLSQP's report; iterations: SLSQP iterations; simulations: stance
    simulations run (every finite-difference perturbation is one); solve_time [s]: wall time;
    time_to_accuracy [s]: wall time until the first SLSQP iterate whose span is within
    ``span_tolerance`` of ``reference_span`` with every constraint satisfied to
    ``constraint_tolerance`` (NaN if never, or no reference was given); max_violation: largest
    relative constraint violation at the returned point; trace: (time [s], span [m],
    max relative violation) per iterate.
    """

    parameters: FloatArray
    span: float
    success: bool
    message: str
    iterations: int
    simulations: int
    solve_time: float
    time_to_accuracy: float
    max_violation: float
    point: ShootingPoint
    trace: tuple[tuple[float, float, float], ...] = field(default=(), repr=False)


class ThrustShooting:
    """Single-shooting evaluation of the thrust step for given step parameters.

    ``spec`` is the thrust :class:`~ljump.jump.step.StepSpec`, ``config`` the ljump config,
    ``touchdown_span`` [m] the gait's (as in the NLP's span estimate). ``rtol``/``atol`` are the
    integrator tolerances and ``method`` its scipy method (default :data:`BASELINE_METHOD`);
    the results of the last ``cache_size`` points are kept so that the objective and every
    constraint at one point cost one simulation.
    """

    def __init__(self, spec: Any, config: Any, touchdown_span: float, *, rtol: float = 1e-9,
                 atol: float = 1e-11, cache_size: int = 32, method: str | None = None) -> None:
        from ljump.jump.simulate import stance_function

        self.spec = spec
        self.config = config
        self.touchdown_span = float(touchdown_span)
        self.rtol, self.atol = rtol, atol
        self.method = method or BASELINE_METHOD
        self.stance = stance_function("long_jump", config.model)
        self.simulations = 0
        self._cache: OrderedDict[bytes, ShootingPoint] = OrderedDict()
        self._cache_size = cache_size

    def evaluate(self, params: FloatArray) -> ShootingPoint:
        """Simulate the step with ``params`` = [theta, phi, l_td, k_s, b_a] (user units)."""
        key = np.asarray(params, dtype=float).tobytes()
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        try:
            point = self._simulate(np.asarray(params, dtype=float))
        except LjumpError:
            # no touchdown, no liftoff or a failed integration: a point the optimizer must
            # leave; large violations instead of NaN keep SLSQP's line search working
            point = ShootingPoint(0.0, 1e5, 0.0, 10.0, 10.0, -10.0, math.nan, ok=False)
        self._cache[key] = point
        if len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return point

    def _simulate(self, params: FloatArray) -> ShootingPoint:
        from ljump.integrate import peak_output, simulate_stance
        from ljump.errors import InfeasibleError
        from ljump.templates.flight import time_to_height
        from ljump.templates.touchdown import (stance_parameters, stance_to_world,
                                               tof_to_touchdown, touchdown_state)

        spec, model = self.spec, self.config.model
        theta, phi, l_td, k_s, b_a = (float(v) for v in params)
        td = tof_to_touchdown(np.asarray(spec.start_position), np.asarray(spec.start_velocity),
                              theta, phi, l_td, np.asarray(spec.p_hip), model.g)
        p_f = np.asarray(td["p_f"], dtype=float).reshape(-1)
        x0, geom = touchdown_state("long_jump", td["p_c"], td["v_c"], p_f, model,
                                   leg_twist=spec.leg_twist,
                                   m2_touchdown_velocity=spec.m2_touchdown_velocity)
        p_st = np.asarray(stance_parameters("long_jump", geom, k_s, b_a), dtype=float).reshape(-1)
        self.simulations += 1
        sim = simulate_stance(self.stance, np.asarray(x0, dtype=float).reshape(-1), p_st,
                              rtol=self.rtol, atol=self.atol, liftoff=True, dense=True,
                              method=self.method)
        if sim.x_liftoff is None:
            raise InfeasibleError("no liftoff")
        signal = "spring_grf_z" if self.config.thrust.grf_limit == "spring" else "grf"
        _, peak = peak_output(sim, signal, component=None if signal == "spring_grf_z" else 2)
        _, z_min = peak_output(sim, "com_position", component=2, minimum=True)
        p_lo, v_lo = (np.asarray(a, dtype=float).reshape(-1)
                      for a in stance_to_world("long_jump", sim.x_liftoff, p_f, model))
        t_fl = float(time_to_height(p_lo[2], v_lo[2], float(spec.flight_end_height), model.g))
        span = float(p_lo[0] - p_f[0]) + float(v_lo[0]) * t_fl + self.touchdown_span
        return ShootingPoint(span=span, peak_grf=float(peak),
                             min_com_height=float(z_min) + float(p_f[2]),
                             liftoff_leg_length=float(np.linalg.norm(p_lo - p_f)),
                             liftoff_lateral_velocity=float(v_lo[1]),
                             liftoff_vertical_velocity=float(v_lo[2]),
                             stance_time=float(sim.t_liftoff))

    def constraints(self, point: ShootingPoint) -> tuple[FloatArray, FloatArray]:
        """(inequalities >= 0, equalities = 0), scaled to O(1) (forces in kN)."""
        th = self.config.thrust
        ineq = np.array([(th.max_vertical_grf - point.peak_grf) / 1e3,
                         point.min_com_height - th.min_com_height,
                         th.max_liftoff_leg_length - point.liftoff_leg_length,
                         point.liftoff_vertical_velocity])
        eq = np.array([point.liftoff_lateral_velocity - th.liftoff_lateral_velocity])
        return ineq, eq

    def max_violation(self, point: ShootingPoint) -> float:
        """Largest constraint violation in the scaled units of :meth:`constraints`."""
        ineq, eq = self.constraints(point)
        return float(max(np.max(np.maximum(-ineq, 0.0)), np.max(np.abs(eq))))


def solve_thrust_single_shooting(spec: Any, config: Any, touchdown_span: float, *,
                                 reference_span: float | None = None,
                                 span_tolerance: float = 1e-3,
                                 constraint_tolerance: float = 5e-3,
                                 rtol: float = 1e-9, fd_step: float = 1e-5,
                                 ftol: float = 1e-8, max_iter: int = 100,
                                 method: str | None = None) -> BaselineResult:
    """Optimize the thrust step the paper's way, from the same initial guess as the NLP.

    ``fd_step`` is the forward-difference step in scaled variables (rad, m, 10 kN/m,
    0.1 m/rad); with ``rtol`` = 1e-9 the integration noise (~1e-9 relative) is far below the
    difference it resolves. ``reference_span`` [m] (ljump's re-simulated optimum) defines
    "equal accuracy": the first iterate within ``span_tolerance`` (relative) of it with every
    constraint within ``constraint_tolerance`` (scaled units: kN, m, m/s) sets
    ``time_to_accuracy``. ``method``: the stance integrator (:class:`ThrustShooting`).
    """
    from scipy.optimize import minimize

    shoot = ThrustShooting(spec, config, touchdown_span, rtol=rtol, atol=rtol * 1e-2, method=method)
    b = spec.bounds
    lower = np.array([b.theta[0], b.phi[0], b.l_td[0], b.k_s[0], b.b_a[0]]) / PARAMETER_SCALES
    upper = np.array([b.theta[1], b.phi[1], b.l_td[1], b.k_s[1], b.b_a[1]]) / PARAMETER_SCALES
    z0 = np.clip(spec.guess.as_array() / PARAMETER_SCALES, lower, upper)

    def point(z: FloatArray) -> ShootingPoint:
        return shoot.evaluate(np.asarray(z) * PARAMETER_SCALES)

    start = time.perf_counter()
    trace: list[tuple[float, float, float]] = []
    reached = math.nan

    def callback(z: FloatArray) -> None:
        nonlocal reached
        pt = point(z)
        viol = shoot.max_violation(pt)
        trace.append((time.perf_counter() - start, pt.span, viol))
        if (reference_span is not None and math.isnan(reached) and pt.ok
                and abs(pt.span - reference_span) <= span_tolerance * abs(reference_span)
                and viol <= constraint_tolerance):
            reached = time.perf_counter() - start

    res = minimize(lambda z: -point(z).span, z0, method="SLSQP",
                   bounds=list(zip(lower, upper)),
                   constraints=[{"type": "ineq", "fun": lambda z: shoot.constraints(point(z))[0]},
                                {"type": "eq", "fun": lambda z: shoot.constraints(point(z))[1]}],
                   options={"ftol": ftol, "maxiter": max_iter, "eps": fd_step},
                   callback=callback)
    elapsed = time.perf_counter() - start
    final = point(res.x)
    return BaselineResult(parameters=np.asarray(res.x) * PARAMETER_SCALES, span=final.span,
                          success=bool(res.success), message=str(res.message),
                          iterations=int(res.nit), simulations=shoot.simulations,
                          solve_time=elapsed, time_to_accuracy=reached,
                          max_violation=shoot.max_violation(final), point=final,
                          trace=tuple(trace))
