"""The staged optimization of the paper: gait -> thrust -> landing -> checked result and plan.

:func:`optimize_jump` is the composition root: one example of combining the pieces (gait,
step problems, built-in terms, transcription, re-simulation, plan). Users can assemble their own
from :mod:`ljump.jump.step` and :mod:`ljump.jump.terms`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from ljump.errors import InfeasibleError, SolverError
from ljump.jump.simulate import SimulatedStep, StepParameters, simulate_step
from ljump.jump.step import StepProblem, StepSolution, StepSpec
from ljump.jump.builtin_terms import add_builtin_terms
from ljump.jump.terms import add_landing_terms, add_thrust_terms

#: Table IV of the paper (6 m/s, right thrust leg): the initial guesses of both steps.
TABLE_IV_THRUST = StepParameters(math.radians(28.8), math.radians(-12.3), 0.89, 16.5e3, 0.16)
TABLE_IV_LANDING = StepParameters(math.radians(24.8), math.radians(-14.4), 0.97, 14.4e3, -0.01)

#: structural terms that are not physical limits (no sensitivity is reported for them).
STRUCTURAL_TERMS = ("liftoff_spring_force", "spring_force_nonnegative", "touchdown_reachable",
                    "liftoff_vertical_velocity")

StepHook = Callable[[StepProblem], None]


def make_transcription(cfg: Any, method: str | None = None) -> Any:
    """The transcription strategy of a :class:`ljump.config.TranscriptionConfig`."""
    from ljump.transcription.collocation import Collocation
    from ljump.transcription.mesh import Mesh
    from ljump.transcription.multiple_shooting import MultipleShooting

    name = method or cfg.method
    if cfg.graded_intervals > 0 and cfg.graded_fraction > 0:
        mesh = Mesh.graded(cfg.intervals, cfg.graded_fraction, cfg.graded_intervals)
    else:
        mesh = Mesh.uniform(cfg.intervals)
    if name == "multiple_shooting":
        return MultipleShooting(mesh=mesh, integrator="rk4", substeps=cfg.substeps)
    return Collocation(mesh=mesh, degree=cfg.degree, scheme=cfg.scheme)


def ipopt_options(solver: Any) -> dict[str, Any]:
    """IPOPT options of a :class:`ljump.config.SolverConfig`."""
    return {"tol": solver.tol, "constr_viol_tol": solver.constr_viol_tol,
            "max_iter": solver.max_iter, "print_level": solver.print_level,
            "linear_solver": solver.linear_solver, "mu_strategy": solver.mu_strategy,
            "mu_init": solver.mu_init}


def use_codegen(problem: StepProblem, solver: Any) -> None:
    """With ``solver.codegen``, compiled per-call derivative Functions (cached on disk) replace
    CasADi's virtual machine in the structured Jacobian and Hessian."""
    if getattr(solver, "codegen", False):
        from ljump.bench.codegen import compiled

        problem.nlp.derivative_hook = compiled


def _mirror(step: StepParameters, leg: str) -> StepParameters:
    """Table IV is for a right thrust leg; a left leg mirrors phi."""
    return step if leg == "right" else replace(step, phi=-step.phi)


def _other(leg: str) -> str:
    return "left" if leg == "right" else "right"


@dataclass(frozen=True)
class Accuracy:
    """NLP value vs adaptive re-simulation for one step: {name: (nlp, resimulated, rel_err)}."""

    entries: dict[str, tuple[float, float, float]]

    def max_error(self) -> float:
        return max((e[2] for e in self.entries.values()), default=0.0)


@dataclass(frozen=True)
class JumpResult:
    """Everything ``ljump optimize`` reports (see DESIGN section 8)."""

    speed: float
    config: Any
    gait: Any
    thrust: StepSolution
    landing: StepSolution
    thrust_sim: SimulatedStep
    landing_sim: SimulatedStep
    span: dict[str, float]
    sensitivities: dict[str, float]
    accuracy: dict[str, Accuracy]
    tof_error: float
    final_tof_position: np.ndarray
    final_tof_velocity: np.ndarray
    transcription: str
    timings: dict[str, float] = field(default_factory=dict)


def thrust_spec(gait: Any, config: Any) -> StepSpec:
    """The thrust step starts at the gait's TOF before a step of the gait's stance leg."""
    leg = config.gait.stance_leg
    return StepSpec("thrust", tuple(gait.tof_position), tuple(gait.tof_velocity),
                    tuple(config.gait.p_hip(leg)), config.thrust.bounds,
                    _mirror(TABLE_IV_THRUST, leg), float(gait.touchdown_height),
                    leg_twist=config.conventions.leg_twist,
                    m2_touchdown_velocity=config.conventions.m2_touchdown_velocity)


def landing_spec(apex_position: np.ndarray, apex_velocity: np.ndarray, config: Any) -> StepSpec:
    """The landing step starts at the apex after the thrust and uses the other leg."""
    leg = _other(config.gait.stance_leg)
    return StepSpec("landing", tuple(map(float, apex_position)), tuple(map(float, apex_velocity)),
                    tuple(config.gait.p_hip(leg)), config.landing.bounds,
                    _mirror(TABLE_IV_LANDING, config.gait.stance_leg), None,
                    leg_twist=config.conventions.leg_twist,
                    m2_touchdown_velocity=config.conventions.m2_touchdown_velocity)


def build_thrust(gait: Any, config: Any, transcription: Any,
                 hooks: tuple[StepHook, ...] = ()) -> StepProblem:
    """The thrust-step problem with its Table III terms (plus user ``hooks``)."""
    problem = StepProblem(thrust_spec(gait, config), config.model, transcription,
                          ipopt_options(config.solver))
    use_codegen(problem, config.solver)
    add_thrust_terms(problem, config.thrust, float(gait.touchdown_span))
    add_builtin_terms(problem, config.thrust.terms)  # the YAML-switched thrust.terms
    for hook in hooks:
        hook(problem)
    return problem


def build_landing(apex_position: np.ndarray, apex_velocity: np.ndarray, gait: Any, config: Any,
                  transcription: Any, hooks: tuple[StepHook, ...] = ()) -> StepProblem:
    """The landing-step problem: back to the gait's TOF state."""
    problem = StepProblem(landing_spec(apex_position, apex_velocity, config), config.model,
                          transcription, ipopt_options(config.solver))
    use_codegen(problem, config.solver)
    # the gait's step for the landing leg: the gait's phi is for its stance leg, mirrored here
    gait_step = StepParameters(gait.theta, -gait.phi, gait.l_td, gait.k_s, 0.0)
    add_landing_terms(problem, config.landing, config.thrust.grf_limit,
                      float(gait.tof_position[2]), gait.tof_velocity, gait_step)
    add_builtin_terms(problem, config.landing.terms)  # the YAML-switched landing.terms
    for hook in hooks:
        hook(problem)
    return problem


def check_solution(sol: StepSolution) -> None:
    """Raise (InfeasibleError / SolverError) with IPOPT's status and violated terms on failure."""
    if not sol.success:
        try:
            sol.raise_for_status()
        except (InfeasibleError, SolverError) as exc:
            raise type(exc)(f"{sol.name} step: {exc}") from None
        raise SolverError(f"{sol.name} step: IPOPT status {sol.status}")


def resimulate(sol: StepSolution, spec: StepSpec, params: Any, *, method: str = "Radau",
               rtol: float = 1e-10) -> SimulatedStep:
    """The step re-simulated with an adaptive integrator (default Radau, rtol 1e-10, atol
    rtol/100); ``params`` are the template constants
    (:class:`~ljump.templates.params.ModelParams`)."""
    return simulate_step("long_jump", spec.start_position, spec.start_velocity, sol.parameters,
                         spec.p_hip, params, leg_twist=spec.leg_twist,
                         m2_touchdown_velocity=spec.m2_touchdown_velocity, rtol=rtol,
                         atol=rtol * 1e-2, method=method)


def _rel(a: float, b: float, floor: float) -> float:
    return abs(a - b) / max(abs(b), floor)


def step_accuracy(sol: StepSolution, sim: SimulatedStep, grf_limit: str) -> Accuracy:
    """Discretization error of each reported quantity: the value the NLP saw (its constraint
    points, its liftoff node) against the adaptive re-simulation.

    Errors are relative to max(|resimulated|, scale), where the scale is 1 m, 1 m/s or the
    force bound, so quantities whose target is zero (lateral velocity) get an absolute error.
    """
    terms = sol.terms
    v_lo = sol.values["liftoff_velocity"]
    p_lo = sol.values["liftoff_position"]
    pairs: dict[str, tuple[float, float, float]] = {
        "stance_time": (sol.stance_time, sim.stance_time, 1e-3),
        "liftoff_position_x": (float(p_lo[0]), float(sim.liftoff_position[0]), 1.0),
        "liftoff_velocity_x": (float(v_lo[0]), float(sim.liftoff_velocity[0]), 1.0),
        "liftoff_velocity_z": (float(v_lo[2]), float(sim.liftoff_velocity[2]), 1.0),
        "liftoff_lateral_velocity": (float(v_lo[1]), float(sim.liftoff_velocity[1]), 1.0),
    }
    bounded = sim.peak_vertical_grf_spring if grf_limit == "spring" else sim.peak_vertical_grf_total
    checks = {"max_vertical_grf": (bounded, 1e3), "min_com_height": (sim.min_com_height, 1.0),
              "liftoff_leg_length": (sim.liftoff_leg_length, 1.0),
              "touchdown_leg_length": (sim.touchdown_leg_length, 1.0)}
    for name, (resim, scale) in checks.items():
        if name in terms:
            pairs[name] = (float(terms[name].value), float(resim), scale)
    return Accuracy({name: (a, b, _rel(a, b, scale)) for name, (a, b, scale) in pairs.items()})


def apex_after(sim: SimulatedStep, g: float) -> tuple[np.ndarray, np.ndarray]:
    """Top of flight after a step's liftoff (requires a rising CoM)."""
    from ljump.templates.flight import apex

    if sim.liftoff_velocity[2] <= 0:
        raise InfeasibleError("the CoM falls at liftoff: no top of flight after the step")
    _, p, v = apex(sim.liftoff_position, sim.liftoff_velocity, g)
    return np.asarray(p, dtype=float), np.asarray(v, dtype=float)


def optimize_jump(speed: float, config: Any, *, transcription: str | None = None,
                  gait: Any = None, thrust_hooks: tuple[StepHook, ...] = (),
                  landing_hooks: tuple[StepHook, ...] = (),
                  warm_start: JumpResult | None = None) -> JumpResult:
    """Gait at ``speed`` [m/s], then the thrust and landing NLPs, each re-simulated.

    ``warm_start``: a neighbouring result (same transcription) whose primal-dual solutions
    start IPOPT; ignored if the problem sizes differ.

    Raises InfeasibleError / SolverError (one line: step, IPOPT status, violated terms) when a
    step does not converge; nothing is passed off as a result.
    """
    from ljump.gait.running import solve_gait

    timings: dict[str, float] = {}
    start = time.perf_counter()
    if gait is None:
        gait = solve_gait(speed, config.gait, config.model)
    timings["gait"] = time.perf_counter() - start
    method = transcription or config.transcription.method
    tr = make_transcription(config.transcription, method)

    start = time.perf_counter()
    thrust_problem = build_thrust(gait, config, tr, thrust_hooks)
    thrust = thrust_problem.solve(warm_start=_compatible(warm_start, "thrust", thrust_problem))
    timings["thrust"] = time.perf_counter() - start
    check_solution(thrust)
    thrust_sim = resimulate(thrust, thrust_problem.spec, config.model)

    apex_p, apex_v = apex_after(thrust_sim, config.model.g)
    landing, landing_sim, timings["landing"] = solve_landing(apex_p, apex_v, gait, config, tr,
                                                             hooks=landing_hooks,
                                                             warm_start=warm_start)

    final_p, final_v = apex_after(landing_sim, config.model.g)
    target = np.array([gait.tof_position[2], gait.tof_velocity[0], gait.tof_velocity[1], 0.0])
    reached = np.array([final_p[2], final_v[0], final_v[1], final_v[2]])
    tof_error = float(np.linalg.norm(reached - target))

    span = span_breakdown(thrust, thrust_sim, landing_sim, gait, config.model.g)
    sens = {name: rep.sensitivity for name, rep in thrust.terms.items()
            if rep.active and rep.kind in ("constraint", "bound") and name not in STRUCTURAL_TERMS}
    accuracy = {"thrust": step_accuracy(thrust, thrust_sim, config.thrust.grf_limit),
                "landing": step_accuracy(landing, landing_sim, config.thrust.grf_limit)}
    if "span" in thrust.terms:
        span_nlp = float(thrust.terms["span"].value)
        accuracy["thrust"].entries["span_estimate"] = (span_nlp, span["thrust_estimate"],
                                                       _rel(span_nlp, span["thrust_estimate"], 1.0))
    return JumpResult(speed=speed, config=config, gait=gait, thrust=thrust, landing=landing,
                      thrust_sim=thrust_sim, landing_sim=landing_sim, span=span,
                      sensitivities=sens, accuracy=accuracy, tof_error=tof_error,
                      final_tof_position=final_p, final_tof_velocity=final_v,
                      transcription=method, timings=timings)


def solve_landing(apex_position: np.ndarray, apex_velocity: np.ndarray, gait: Any, config: Any,
                  transcription: Any, *, hooks: tuple[StepHook, ...] = (),
                  warm_start: JumpResult | None = None) -> tuple[StepSolution, SimulatedStep, float]:
    """The landing step from a flight apex (template point [m], velocity [m/s]) back to
    ``gait``'s TOF: built, solved (warm-started from ``warm_start``'s landing where the NLP
    layout fits), checked and re-simulated. Returns the solution, its re-simulation and the
    build-and-solve wall time [s].

    Raises InfeasibleError / SolverError as :func:`check_solution`.
    """
    start = time.perf_counter()
    problem = build_landing(apex_position, apex_velocity, gait, config, transcription, hooks)
    solution = problem.solve(warm_start=_compatible(warm_start, "landing", problem))
    elapsed = time.perf_counter() - start
    check_solution(solution)
    return solution, resimulate(solution, problem.spec, config.model), elapsed


def _compatible(previous: JumpResult | None, step: str,
                problem: StepProblem) -> StepSolution | None:
    """The previous result's step solution if it fits this problem's NLP layout."""
    if previous is None:
        return None
    sol: StepSolution = getattr(previous, step)
    # user or YAML terms switched on/off between cases change the constraint count
    if sol.nlp.x.size != problem.nlp.n_variables \
            or sol.nlp.lam_g.size != problem.nlp.n_constraints:
        return None
    return sol


def span_breakdown(thrust: StepSolution, thrust_sim: SimulatedStep, landing_sim: SimulatedStep,
                   gait: Any, g: float) -> dict[str, float]:
    """Fig. 4 span [m], from the re-simulated steps.

    takeoff: thrust foot -> CoM x at liftoff; flight: CoM x from liftoff to the landing
    touchdown; touchdown: CoM -> landing foot at touchdown; total: footprint to footprint.
    thrust_estimate: the thrust stage's own estimate (flight to the gait's touchdown height, the
    gait's touchdown span), as the paper optimizes it.
    """
    from ljump.templates.flight import time_to_height

    foot_t = thrust_sim.foot_position
    lo_p, lo_v = thrust_sim.liftoff_position, thrust_sim.liftoff_velocity
    takeoff = float(lo_p[0] - foot_t[0])
    flight = float(landing_sim.touchdown_position[0] - lo_p[0])
    touchdown = float(landing_sim.foot_position[0] - landing_sim.touchdown_position[0])
    t_est = float(time_to_height(lo_p[2], lo_v[2], float(gait.touchdown_height), g))
    estimate = takeoff + float(lo_v[0]) * t_est + float(gait.touchdown_span)
    return {"takeoff": takeoff, "flight": flight, "touchdown": touchdown,
            "total": takeoff + flight + touchdown, "thrust_estimate": estimate}

