"""One step of a running jump (thrust or landing) as an NLP built from named terms.

A step is the chain ``start flight state -> ballistic flight (closed form) -> touchdown (eq 12,
footnote 1) -> Long Jump 3D-SLIP stance (transcribed, free duration) -> liftoff -> flight``.
Its decision variables are the five parameters of Table III and the stance duration.

Every constraint and objective is a :class:`Term`: a name, a function of a :class:`Quantities`
view, and where it is evaluated (``at``): ``"path"`` (every stance point of the transcription),
``"touchdown"``, ``"liftoff"`` or ``"flight"`` (sampled points of the ballistic flight after
liftoff). The built-in thrust and landing terms use exactly the mechanism that users get through
:meth:`StepProblem.add_constraint` and :meth:`StepProblem.add_objective`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from ljump.errors import ConfigError, InfeasibleError, LjumpError
from ljump.jump.simulate import StepParameters, simulate_step, stance_function
from ljump.templates.params import ModelParams
from ljump.transcription.phase import Phase
from ljump.transcription.problem import NlpProblem, NlpSolution

#: names of the decision variables, in the order of Table III, then the stance duration.
STEP_VARIABLES = ("theta", "phi", "l_td", "k_s", "b_a", "stance_time")
#: scale of each variable inside the NLP (k_s in 10 kN/m, b_a in 0.1 m/rad, time in 0.1 s).
VARIABLE_SCALES = {"theta": 1.0, "phi": 1.0, "l_td": 1.0, "k_s": 1e4, "b_a": 0.1,
                   "stance_time": 0.1}

#: every quantity of the symbolic view with its unit and where it exists.
QUANTITIES: dict[str, str] = {
    "com_position": "CoM position, world frame [m] (3)",
    "com_velocity": "CoM velocity [m/s] (3)",
    "com_acceleration": "CoM acceleration [m/s^2] (3)",
    "grf": "total ground reaction force m1(a1-g)+m2(a2-g) [N] (3); zero in flight",
    "spring_force": "leg spring force f_s, eq (5) [N]; zero in flight",
    "spring_grf_z": "vertical component of the spring force f_s r_z [N]",
    "spring_grf": "leg-spring force on the ground f_s r_hat [N] (3), no passive m2 impact; "
                  "zero in flight",
    "leg_length": "|p_c - p_f| [m] (flight: to the last footprint)",
    "foot_position": "stance foot (anchor) position, world [m] (3)",
    "time": "time since touchdown [s] (flight: since liftoff)",
    "stance_time": "stance duration [s]",
    "theta": "touchdown angle from vertical [rad]",
    "phi": "lateral touchdown angle [rad]",
    "l_td": "touchdown leg length [m]",
    "k_s": "leg stiffness [N/m]",
    "b_a": "leg lengthening parameter [m/rad]",
}
LOCATIONS = ("path", "touchdown", "liftoff", "flight")

#: flight samples used by terms evaluated ``at="flight"``.
FLIGHT_SAMPLES = 24

#: iteration cap of a cold monotone-barrier attempt before the adaptive fallback (the built-in
#: thrust and landing problems converge in 12-25 iterations at 4-8 m/s).
MONOTONE_ATTEMPT_ITERATIONS = 100


class Quantities:
    """Read-only named symbolic quantities at one point of a step (see :data:`QUANTITIES`).

    Attribute access (``q.grf[2]``) and item access (``q["grf"]``) both work; an unknown name
    raises an error that lists the available ones.
    """

    def __init__(self, values: dict[str, Any], where: str) -> None:
        self._values = values
        self._where = where

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return self[name]

    def __getitem__(self, name: str) -> Any:
        try:
            return self._values[name]
        except KeyError:
            raise LjumpError(f"quantity {name!r} is not available at {self._where!r}; "
                             f"available: {', '.join(sorted(self._values))}") from None

    def names(self) -> list[str]:
        return sorted(self._values)


TermFunction = Callable[[Quantities], Any]


@dataclass(frozen=True)
class Term:
    """A named constraint (``lower <= fn(q) <= upper``) or objective (``weight * fn(q)``).

    ``at`` in :data:`LOCATIONS`; path and flight terms hold at every point; ``scale`` divides
    the constraint inside the NLP (e.g. 1e3 for forces). ``sense`` is 'min' or 'max'.
    """

    name: str
    fn: TermFunction
    at: str
    kind: str = "constraint"
    lower: float = -math.inf
    upper: float = math.inf
    scale: float = 1.0
    weight: float = 1.0
    sense: str = "min"
    interior_only: bool = False


@dataclass(frozen=True)
class StepSpec:
    """What defines one step problem.

    start_position / start_velocity: the flight state where the step's simulation starts (a
    top of flight) [m, m/s]; p_hip: CoM-to-hip vector of the stance leg [m]; bounds: Table III
    bounds (a :class:`ljump.config.StepBounds`); guess: initial step parameters;
    flight_end_height: CoM height where the flight after liftoff ends [m], or None for the apex.
    """

    name: str
    start_position: tuple[float, float, float]
    start_velocity: tuple[float, float, float]
    p_hip: tuple[float, float, float]
    bounds: Any
    guess: StepParameters
    flight_end_height: float | None
    leg_twist: str = "min_rotation"
    m2_touchdown_velocity: str = "com"


#: [m] the guessed touchdown height stays this far below the flight's apex (bounded_guess)
GUESS_TOUCHDOWN_MARGIN = 0.01


def apex_height(z: Any, vz: Any, g: float) -> Any:
    """Highest CoM height [m] of a flight from height ``z`` [m] at vertical speed ``vz`` [m/s]
    (numbers or CasADi expressions)."""
    return z + vz ** 2 / (2 * g)


def bounded_guess(spec: StepSpec, g: float) -> StepParameters:
    """``spec.guess`` clipped to ``spec.bounds``, with a touchdown the flight reaches.

    Clipping can put the touchdown above the flight's apex (e.g. theta <= 0.06 rad from an apex
    at 0.95 m: the foot of a near-vertical 0.97 m leg touches down only above 0.97 m); then
    ``l_td`` is lowered, within its bounds, to GUESS_TOUCHDOWN_MARGIN below the apex, and if the
    shortest leg is still too long, ``theta`` is raised. Without this the guess's touchdown
    state was NaN and the build failed with a NaN error on a term. g: gravity [m/s²].
    """
    from ljump.templates.touchdown import touchdown_height

    b = spec.bounds
    guess = {name: float(np.clip(getattr(spec.guess, name), *getattr(b, name)))
             for name in ("theta", "phi", "l_td", "k_s", "b_a")}
    apex_z = apex_height(spec.start_position[2], spec.start_velocity[2], g)
    highest = apex_z - GUESS_TOUCHDOWN_MARGIN  # the highest touchdown the guess may have [m]

    def too_high() -> bool:
        return float(touchdown_height(guess["theta"], guess["l_td"], spec.p_hip)) > highest

    reach = highest + spec.p_hip[2]  # l_td cos(theta) of a touchdown at that height [m]
    if too_high():
        guess["l_td"] = float(np.clip(reach / math.cos(guess["theta"]), *b.l_td))
    if too_high():  # the shortest leg: tilt it
        lowest = float(touchdown_height(b.theta[1], b.l_td[0], spec.p_hip))
        if lowest > highest:
            raise InfeasibleError(
                f"{spec.name} step: the flight's apex ({apex_z:.3f} m) is below the lowest touchdown "
                f"height the bounds allow ({lowest:.3f} m, l_td >= {b.l_td[0]} m at theta <= {b.theta[1]:.3f} rad)")
        guess["theta"] = float(np.clip(math.acos(reach / guess["l_td"]), *b.theta))
    return replace(spec.guess, **guess)


@dataclass(frozen=True)
class TermReport:
    """A named term of a solved step: value (worst over points for path terms), bounds,
    whether a bound is active, the multiplier (summed over points) and, for constraints,
    d objective / d bound of the active bound (objective in its own sense and units)."""

    name: str
    at: str
    kind: str
    value: float
    lower: float
    upper: float
    active: bool
    multiplier: float
    sensitivity: float


@dataclass(frozen=True)
class StepSolution:
    """A solved step: solver report, parameters, named terms and the NLP trajectory."""

    name: str
    success: bool
    status: str
    iterations: int
    solve_time: float
    build_time: float
    objective: float
    parameters: StepParameters
    stance_time: float
    terms: dict[str, TermReport]
    values: dict[str, np.ndarray]
    trajectory: dict[str, Any]
    nlp: NlpSolution = field(repr=False)

    def raise_for_status(self) -> None:
        """Raise InfeasibleError / SolverError (one line, with the violated terms) on failure."""
        self.nlp.raise_for_status()

    @property
    def active(self) -> list[str]:
        return [n for n, t in self.terms.items() if t.active]


class StepProblem:
    """Builder of one step NLP. Add terms, then :meth:`solve`.

    Parameters: ``spec`` (:class:`StepSpec`), ``params`` (Table I), ``transcription``
    (a :class:`~ljump.transcription.phase.Transcription`), ``ipopt_options``.
    """

    def __init__(self, spec: StepSpec, params: ModelParams, transcription: Any,
                 ipopt_options: dict[str, Any] | None = None) -> None:
        import time

        start = time.perf_counter()
        self.spec = spec
        self.params = params
        self.ipopt_options = dict(ipopt_options or {})
        self.nlp = NlpProblem(spec.name)
        self._terms: dict[str, Term] = {}
        self._term_exprs: dict[str, ca.MX] = {}
        self.guess = bounded_guess(spec, params.g)
        self.guess_step = simulate_step("long_jump", spec.start_position, spec.start_velocity,
                                        self.guess, spec.p_hip, params, leg_twist=spec.leg_twist,
                                        m2_touchdown_velocity=spec.m2_touchdown_velocity,
                                        rtol=1e-7, atol=1e-9)
        self.var = self._declare_variables()
        self._build_chain(transcription)
        self._build_view()
        self.build_time = time.perf_counter() - start

    # -- construction ---------------------------------------------------------------------
    def _declare_variables(self) -> dict[str, ca.MX]:
        b = self.spec.bounds
        g = self.guess
        guesses = {"theta": g.theta, "phi": g.phi, "l_td": g.l_td, "k_s": g.k_s, "b_a": g.b_a,
                   "stance_time": self.guess_step.stance_time}
        out = {}
        for name in STEP_VARIABLES:
            lo, hi = getattr(b, name)
            guess = float(np.clip(guesses[name], lo, hi))  # the five parameters are already (bounded_guess)
            out[name] = self.nlp.variable(name, lower=lo, upper=hi, scale=VARIABLE_SCALES[name],
                                          guess=guess)
        return out

    def _build_chain(self, transcription: Any) -> None:
        from ljump.templates.touchdown import (stance_parameters, tof_to_touchdown,
                                               touchdown_height, touchdown_state)

        v, p = self.var, self.params
        self.start_position = self.nlp.parameter("start_position", 3, self.spec.start_position)
        self.start_velocity = self.nlp.parameter("start_velocity", 3, self.spec.start_velocity)
        p_hip = ca.DM(self.spec.p_hip)
        # The CoM must still be above the touchdown height, or the flight never touches down.
        z_td = touchdown_height(v["theta"], v["l_td"], p_hip)
        apex_z = apex_height(self.start_position[2], self.start_velocity[2], p.g)
        self.nlp.constraint("touchdown_reachable", apex_z - z_td, lower=1e-3, kind="point")
        td = tof_to_touchdown(self.start_position, self.start_velocity, v["theta"], v["phi"],
                              v["l_td"], p_hip, p.g)
        self.touchdown_time = td["t_flight"]
        self.foot = td["p_f"]
        x0, geom = touchdown_state("long_jump", td["p_c"], td["v_c"], td["p_f"], p,
                                   leg_twist=self.spec.leg_twist,
                                   m2_touchdown_velocity=self.spec.m2_touchdown_velocity)
        self.stance_params = stance_parameters("long_jump", geom, v["k_s"], v["b_a"])
        self.dynamics = stance_function("long_jump", p)
        phase = Phase("stance", self.dynamics, x0, self.stance_params, v["stance_time"],
                      state_scale=self._state_scale())
        self.phase = transcription.discretize(self.nlp, phase)
        # the guess stance duration is the guess simulation's liftoff time, so its states
        # interpolate directly onto the mesh (no second simulation)
        self.phase.set_state_guess(self.nlp, self.guess_step.state_at)

    def _state_scale(self) -> np.ndarray:
        """Typical magnitude of each stance state, from the guess simulation (with floors that
        keep near-zero states, e.g. m2's offsets p2', from being over-scaled)."""
        mag = np.max(np.abs(self.guess_step.x), axis=0)
        floors = np.array([0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-3,
                           1e-2, 1e-2, 1e-2])
        return np.maximum(mag, floors)

    def _point_function(self) -> ca.Function:
        """SX Function (x, p_stance, foot, decision) -> every stance quantity at one point."""
        x = ca.SX.sym("x", self.dynamics.size1_in(0))
        ps = ca.SX.sym("p", self.dynamics.size1_in(1))
        foot = ca.SX.sym("foot", 3)
        dec = ca.SX.sym("decision", len(STEP_VARIABLES))
        out = self.dynamics(x=x, p=ps)
        com = out["com_position"] + foot
        grf = out["grf"]
        values = {
            "com_position": com, "com_velocity": out["com_velocity"],
            "com_acceleration": grf / self.params.m + ca.DM(self.params.gravity()),
            "grf": grf, "spring_force": out["spring_force"],
            "spring_grf_z": out["spring_grf_z"], "leg_length": out["leg_length"],
            "foot_position": foot,
            # r_hat points from the foot to m1 (Table II: p1 = r1 r_hat, r1 > 0 in stance)
            "spring_grf": out["spring_force"] * out["p1"] / ca.norm_2(out["p1"]),
        }
        names = list(values)
        return ca.Function("step_point", [x, ps, foot, dec], [values[n] for n in names],
                           ["x", "p", "foot", "decision"], names)

    def _build_view(self) -> None:
        self._point_fn = self._point_function()
        self._decision = ca.vertcat(*[self.var[n] for n in STEP_VARIABLES])
        disc = self.phase
        self._path_states = disc.point_states("all")
        self._path_times = disc.point_times("all")
        m = self._path_states.size2()
        # A registered map block: the structured Hessian then differentiates one SX point
        # function instead of pushing the whole MX graph through CasADi's Hessian (~3x
        # cheaper Hessian evaluations, ~1.8x faster thrust solve).
        res = self.nlp.map_block(self._point_fn, m, [
            self._path_states, ca.repmat(self.stance_params, 1, m),
            ca.repmat(self.foot, 1, m), ca.repmat(self._decision, 1, m)])
        self._path_values = dict(zip(self._point_fn.name_out(), res))
        self._path_values["time"] = self._path_times.T
        x_lo = disc.final_state
        self.touchdown = self._point_quantities(disc.node_states[:, 0], ca.MX(0), "touchdown")
        self.liftoff = self._point_quantities(x_lo, self.var["stance_time"], "liftoff")
        self._flight_values = self._flight_quantities()

    def _common(self) -> dict[str, Any]:
        common = {n: self.var[n] for n in STEP_VARIABLES}
        return common

    def _point_quantities(self, x: ca.MX, time: ca.MX, where: str) -> dict[str, Any]:
        res = self._point_fn(x, self.stance_params, self.foot, self._decision)
        values = dict(zip(self._point_fn.name_out(), res))
        values["time"] = time
        values.update(self._common())
        return values

    def _flight_quantities(self) -> dict[str, Any]:
        """Ballistic flight after liftoff, sampled at FLIGHT_SAMPLES points (incl. both ends)."""
        from ljump.templates.flight import flight_state, time_to_height

        p_lo, v_lo = self.liftoff["com_position"], self.liftoff["com_velocity"]
        g = self.params.g
        if self.spec.flight_end_height is None:
            t_end = v_lo[2] / g
        else:
            t_end = time_to_height(p_lo[2], v_lo[2], self.spec.flight_end_height, g)
        self.flight_duration = t_end
        taus = np.linspace(0.0, 1.0, FLIGHT_SAMPLES)
        pos, vel = [], []
        for tau in taus:
            p_t, v_t = flight_state(p_lo, v_lo, tau * t_end, g)
            pos.append(p_t)
            vel.append(v_t)
        com = ca.horzcat(*pos)
        foot = ca.repmat(self.foot, 1, FLIGHT_SAMPLES)
        values: dict[str, Any] = {
            "com_position": com, "com_velocity": ca.horzcat(*vel),
            "com_acceleration": ca.repmat(ca.DM(self.params.gravity()), 1, FLIGHT_SAMPLES),
            "time": (t_end * ca.DM(taus)).T,
            "foot_position": foot,
            # the foot is off the ground: no force; the leg length is to the last footprint
            "grf": ca.DM.zeros(3, FLIGHT_SAMPLES),
            "spring_force": ca.DM.zeros(1, FLIGHT_SAMPLES),
            "spring_grf_z": ca.DM.zeros(1, FLIGHT_SAMPLES),
            "spring_grf": ca.DM.zeros(3, FLIGHT_SAMPLES),
            "leg_length": ca.sqrt(ca.sum1((com - foot) ** 2)),
        }
        return values

    # -- terms ----------------------------------------------------------------------------
    def quantities(self, at: str) -> Quantities:
        """A symbolic view for ``at`` in :data:`LOCATIONS` (path/flight: one column per point,
        for inspection; terms are evaluated point by point)."""
        if at == "touchdown":
            return Quantities(self.touchdown, at)
        if at == "liftoff":
            return Quantities(self.liftoff, at)
        if at == "path":
            return Quantities({**self._path_values, **self._common()}, at)
        if at == "flight":
            return Quantities({**self._flight_values, **self._common()}, at)
        raise ConfigError(f"at={at!r} is not allowed: expected one of {', '.join(LOCATIONS)}")

    def _evaluate_term(self, term: Term) -> ca.MX:
        """The term's expression: a row over points for path/flight, a column otherwise."""
        if term.at not in LOCATIONS:
            raise ConfigError(f"term {term.name!r}: at={term.at!r} is not allowed: expected one "
                              f"of {', '.join(LOCATIONS)}")
        if term.at in ("touchdown", "liftoff"):
            expr = term.fn(self.quantities(term.at))
            return _as_column(expr, term.name)
        values = self._path_values if term.at == "path" else self._flight_values
        n_points = int(values["time"].size2())
        # Evaluate the user function point by point: symbols for one point, then map.
        sym = {k: ca.MX.sym(k, v.size1(), 1) for k, v in values.items()}
        dec = ca.MX.sym("decision", len(STEP_VARIABLES))
        common = {n: dec[i] for i, n in enumerate(STEP_VARIABLES)}
        one = Quantities({**sym, **common}, term.at)
        expr = _as_column(term.fn(one), term.name)
        fn = ca.Function(f"term_{term.name}", [*sym.values(), dec], [expr])
        mapped = fn.map(n_points)
        out = mapped(*values.values(), ca.repmat(self._decision, 1, n_points))
        if term.interior_only:
            out = out[:, 1:-1]
        return out

    def _register(self, term: Term) -> None:
        if not isinstance(term.name, str) or not term.name:
            raise ConfigError(f"term name {term.name!r} is not allowed: expected a non-empty string")
        if term.name in self._terms or term.name in self.nlp.constraint_names \
                or term.name in self.nlp.variable_names:
            raise ConfigError(f"term {term.name!r} already exists in the {self.spec.name} problem")
        try:
            expr = self._evaluate_term(term)
        except ConfigError:
            raise  # already names the term
        except LjumpError as exc:  # e.g. an unknown quantity: say which term asked for it
            raise ConfigError(f"term {term.name!r}: {exc}") from None
        except Exception as exc:  # a user function with the wrong shape or type
            raise ConfigError(f"term {term.name!r}: {_one_line(exc)}") from None
        depends = [ca.depends_on(expr, s) for s in self.nlp_symbols()]
        if not any(depends):
            raise ConfigError(f"term {term.name!r} does not depend on any decision variable")
        guess = np.asarray(self.nlp.guess_value(expr), dtype=float)
        if not np.all(np.isfinite(guess)):
            bad = int(np.size(guess) - np.count_nonzero(np.isfinite(guess)))
            raise ConfigError(f"term {term.name!r} evaluates to NaN/inf at the initial guess "
                              f"({bad} of {np.size(guess)} entries, at={term.at!r})")
        if term.kind == "constraint":
            self.nlp.constraint(term.name, expr, lower=term.lower, upper=term.upper,
                                scale=term.scale, kind="path" if term.at in ("path", "flight")
                                else "point")
        else:
            total = ca.sum2(expr) if expr.size2() > 1 else expr
            if total.numel() != 1:
                raise ConfigError(f"term {term.name!r}: an objective must be scalar, got "
                                  f"{total.size1()}x{total.size2()}")
            self.nlp.objective(term.name, total, weight=term.weight, sense=term.sense)
        self._terms[term.name] = term
        self._term_exprs[term.name] = expr

    def nlp_symbols(self) -> list[ca.MX]:
        """The NLP's decision-variable symbols (for dependency checks)."""
        return self.nlp._symbols()[0]

    def add_constraint(self, name: str, fn: TermFunction, *, at: str, lower: float = -math.inf,
                       upper: float = math.inf, scale: float = 1.0,
                       interior_only: bool = False) -> None:
        """Add ``lower <= fn(q) <= upper`` evaluated ``at`` path|touchdown|liftoff|flight.

        ``fn`` receives a :class:`Quantities` view of one point and returns a CasADi
        expression (scalar or vector); path/flight terms hold at every point
        (``interior_only``: all but the first and last, e.g. where a term is fixed by
        construction at touchdown and by another term at liftoff).
        """
        _check_callable(name, fn)
        for label, bound in (("lower", lower), ("upper", upper), ("scale", scale)):
            if not isinstance(bound, numbers.Real) or math.isnan(bound):
                raise ConfigError(f"term {name!r}: {label}={bound!r} is not allowed: expected "
                                  "a number (use math.inf for no bound)")
        if lower > upper:
            raise ConfigError(f"term {name!r}: lower={lower} exceeds upper={upper}")
        if not (0.0 < scale < math.inf):
            raise ConfigError(f"term {name!r}: scale={scale!r} is not allowed: expected a "
                              "positive finite number")
        self._register(Term(name, fn, at, "constraint", lower, upper, scale,
                            interior_only=interior_only))

    def add_objective(self, name: str, fn: TermFunction, *, at: str, weight: float = 1.0,
                      sense: str = "min") -> None:
        """Add an objective term ``weight * fn(q)`` (path/flight terms: summed over points)."""
        _check_callable(name, fn)
        if sense not in ("min", "max"):
            raise ConfigError(f"term {name!r}: sense={sense!r} is not allowed: 'min' or 'max'")
        if not isinstance(weight, numbers.Real) or not math.isfinite(weight):
            raise ConfigError(f"term {name!r}: weight={weight!r} is not allowed: expected a "
                              "finite number")
        self._register(Term(name, fn, at, "objective", weight=weight, sense=sense))

    def set_bounds(self, name: str, *, lower: float | None = None,
                   upper: float | None = None) -> None:
        """Change the bounds of a term or variable without rebuilding the solver."""
        self.nlp.set_bounds(name, lower=lower, upper=upper)
        # keep what solve() reports (TermReport bounds, bound.* entries) in step with the NLP
        if name in self._terms:
            t = self._terms[name]
            self._terms[name] = replace(t, lower=_reported(lower, t.lower, np.min),
                                        upper=_reported(upper, t.upper, np.max))
        elif name in STEP_VARIABLES:
            lo, hi = getattr(self.spec.bounds, name)
            new = (_reported(lower, lo, np.min), _reported(upper, hi, np.max))
            self.spec = replace(self.spec, bounds=replace(self.spec.bounds, **{name: new}))

    def set_start(self, position: Any, velocity: Any) -> None:
        """Move the start flight state (NLP parameters: no rebuild)."""
        self.nlp.set_parameter("start_position", np.asarray(position, dtype=float))
        self.nlp.set_parameter("start_velocity", np.asarray(velocity, dtype=float))

    @property
    def terms(self) -> dict[str, Term]:
        return dict(self._terms)

    # -- solving --------------------------------------------------------------------------
    def solve(self, warm_start: StepSolution | None = None) -> StepSolution:
        """Solve with IPOPT; never raises on non-convergence (check ``success``)."""
        options = self.ipopt_options
        if warm_start is not None:
            # the cold-start barrier (solver.mu_init) must not override the smaller warm-start
            # one of the NLP layer, which keeps IPOPT near the previous solution
            options = {k: v for k, v in options.items() if k != "mu_init"}
        sol, spent_iterations, spent_time = self._ipopt(options, warm_start)
        values = {n: np.asarray(sol.variables[n]).reshape(-1) for n in STEP_VARIABLES}
        params = StepParameters(*(float(values[n][0]) for n in STEP_VARIABLES[:5]))
        reports = {}
        for name, term in self._terms.items():
            expr_val = np.asarray(sol.value(self._term_exprs[name]), dtype=float).reshape(-1)
            if term.kind == "objective":
                reports[name] = TermReport(name, term.at, "objective", float(np.sum(expr_val)),
                                           -math.inf, math.inf, False, 0.0, 0.0)
                continue
            res = sol.constraints[name]
            worst = _worst(expr_val, term.lower, term.upper)
            mult = float(np.sum(res.multiplier))
            active = bool(np.any(res.active))
            sens = self._sensitivity(sol, name, term) if active else 0.0
            reports[name] = TermReport(name, term.at, "constraint", worst, term.lower,
                                       term.upper, active, mult, sens)
        for name in STEP_VARIABLES:
            lo, hi = getattr(self.spec.bounds, name)
            val = float(values[name][0])
            tol = 1e-6 * max(1.0, abs(val))
            active = (val - lo) < tol or (hi - val) < tol
            if active:
                sens = float(np.sum(sol.bound_sensitivity(name)))
                reports[f"bound.{name}"] = TermReport(f"bound.{name}", "variable", "bound", val,
                                                      lo, hi, True, 0.0, sens)
        trajectory = self.phase.trajectory(sol, samples_per_interval=4)
        trajectory["foot_position"] = sol.value(self.foot).reshape(-1)
        trajectory["touchdown_time"] = float(sol.value(self.touchdown_time).reshape(-1)[0])
        extra = {"foot_position": sol.value(self.foot).reshape(-1),
                 "liftoff_position": sol.value(self.liftoff["com_position"]).reshape(-1),
                 "liftoff_velocity": sol.value(self.liftoff["com_velocity"]).reshape(-1),
                 "touchdown_time": sol.value(self.touchdown_time).reshape(-1),
                 "flight_duration": sol.value(self.flight_duration).reshape(-1)}
        values.update(extra)
        return StepSolution(
            name=self.spec.name, success=sol.success, status=sol.status,
            iterations=sol.iterations + spent_iterations,
            solve_time=sol.solve_time + spent_time, build_time=self.build_time,
            objective=sol.objective, parameters=params,
            stance_time=float(values["stance_time"][0]), terms=reports, values=values,
            trajectory=trajectory, nlp=sol)

    def _ipopt(self, options: dict[str, Any], warm_start: StepSolution | None
               ) -> tuple[NlpSolution, int, float]:
        """IPOPT, plus one fallback: the monotone barrier (the default) is fast from the
        near-feasible guess but can stall on hard problems (e.g. ``grf_limit: total``: 200+
        iterations or none), so a cold monotone attempt is capped at MONOTONE_ATTEMPT_ITERATIONS
        and, if it fails without proving infeasibility, repeated with IPOPT's adaptive barrier.
        Returns the solution and the iterations / seconds of a failed first attempt."""
        warm = None if warm_start is None else warm_start.nlp
        if warm is not None or options.get("mu_strategy") != "monotone":
            return self.nlp.solve(ipopt_options=options, warm_start=warm), 0, 0.0
        limit = int(options.get("max_iter", 3000))
        first = self.nlp.solve(ipopt_options={**options, "max_iter": min(
            limit, MONOTONE_ATTEMPT_ITERATIONS)})
        if first.success or first.status == "Infeasible_Problem_Detected" \
                or limit <= MONOTONE_ATTEMPT_ITERATIONS:
            return first, 0, 0.0
        retry = {**options, "mu_strategy": "adaptive", "mu_init": 0.1}
        return self.nlp.solve(ipopt_options=retry), first.iterations, first.solve_time

    def _sensitivity(self, sol: NlpSolution, name: str, term: Term) -> float:
        """d objective / d (the active bound) of a constraint, summed over its points."""
        return float(np.sum(sol.bound_sensitivity(name)))


def _reported(new: Any, old: float, reduce: Callable[[Any], Any]) -> float:
    """A bound as reported: unchanged if None, the scalar, or the loosest of per-point bounds."""
    if new is None:
        return old
    return float(reduce(np.asarray(new, dtype=float)))


def _check_callable(name: str, fn: Any) -> None:
    if not callable(fn):
        raise ConfigError(f"term {name!r}: fn={fn!r} is not allowed: expected a function "
                          "q -> CasADi expression of the Quantities view q")


def _as_column(expr: Any, name: str) -> ca.MX:
    if isinstance(expr, (int, float)):
        raise ConfigError(f"term {name!r} returned a constant {expr!r}: it must be an "
                          "expression of the step quantities")
    if not isinstance(expr, (ca.MX, ca.SX, ca.DM)):
        raise ConfigError(f"term {name!r} returned {type(expr).__name__}: expected a CasADi "
                          "expression of the quantities")
    mx = ca.MX(expr) if not isinstance(expr, ca.MX) else expr
    if mx.size2() != 1:
        if mx.size1() == 1:
            return mx.T
        raise ConfigError(f"term {name!r} returned shape {mx.size1()}x{mx.size2()}: expected "
                          "a scalar or a column vector")
    return mx


def _worst(values: np.ndarray, lower: float, upper: float) -> float:
    """The value closest to (or furthest beyond) a finite bound: max if an upper bound exists,
    min if only a lower one; the value itself for a scalar."""
    if values.size == 1:
        return float(values[0])
    if math.isfinite(upper) and math.isfinite(lower) and lower == upper:
        return float(values[np.argmax(np.abs(values - lower))])
    if math.isfinite(upper):
        return float(np.max(values))
    if math.isfinite(lower):
        return float(np.min(values))
    return float(np.max(values))


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300]
