"""A phase (free-duration ODE segment) and its discretized form.

:class:`Phase` describes *what* is integrated: ``xdot = f(x, p)`` from the initial-state
expression ``x0`` over a free ``duration``. A :class:`Transcription` (multiple shooting,
collocation) turns it into NLP variables and defect constraints and returns a
:class:`DiscretePhase`, which exposes node times/states, named outputs of the dynamics at the
points where path constraints are imposed, and a numeric trajectory of a solution.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, Union

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ljump.errors import ConfigError

if TYPE_CHECKING:
    from ljump.transcription.problem import NlpProblem, NlpSolution

FloatArray = NDArray[np.float64]
StateGuess = Union[FloatArray, Callable[[float], ArrayLike], None]

POINT_SETS = ("all", "nodes", "collocation")


@dataclass(frozen=True)
class Phase:
    """An ODE segment with free duration.

    Attributes:
        name: prefix of the NLP terms this phase creates (``<name>.x``, ``<name>.dynamics``...).
        dynamics: ``ca.Function`` with inputs ``(x, p)``; output 0 is ``xdot`` [state units/s],
            further named outputs (e.g. 'grf' [N]) can be constrained and are reported.
        x0: initial-state expression (nx x 1) of the problem's variables/parameters.
        params: parameter-vector expression fed to ``dynamics`` (np x 1; may be empty).
        duration: the phase duration expression [s], usually a problem variable.
        state_scale: typical magnitude of each state (nx,), used to scale node/collocation
            states and defect rows; default ones.
        state_guess: (N+1) x nx node states, or ``callable(t_fraction in [0, 1]) -> x``, or
            None to forward-simulate ``dynamics`` from ``x0`` at the guessed parameters.
    """

    name: str
    dynamics: ca.Function
    x0: ca.MX
    params: ca.MX
    duration: ca.MX
    state_scale: FloatArray | None = None
    state_guess: StateGuess = None

    @property
    def nx(self) -> int:
        return int(self.dynamics.size1_in(0))

    @property
    def np_(self) -> int:
        return int(self.dynamics.numel_in(1)) if self.dynamics.n_in() > 1 else 0

    def scale_vector(self) -> FloatArray:
        """The state scale as an (nx,) array (ones when not given)."""
        if self.state_scale is None:
            return np.ones(self.nx)
        scale = np.asarray(self.state_scale, dtype=float).reshape(-1)
        if scale.size != self.nx or np.any(scale <= 0) or np.any(~np.isfinite(scale)):
            raise ConfigError(
                f"phase '{self.name}': state_scale needs {self.nx} positive finite values"
            )
        return scale

    def validate(self) -> None:
        """Check the shapes of dynamics, x0, params and duration (ConfigError naming the phase)."""
        f = self.dynamics
        if f.n_in() not in (1, 2) or f.n_out() < 1:
            raise ConfigError(f"phase '{self.name}': dynamics must map (x, p) -> (xdot, ...)")
        if f.size2_in(0) != 1 or f.numel_out(0) != f.size1_in(0):
            raise ConfigError(f"phase '{self.name}': dynamics output 0 must be xdot of x's size")
        if ca.MX(self.x0).numel() != self.nx:
            raise ConfigError(f"phase '{self.name}': x0 has {ca.MX(self.x0).numel()} "
                              f"elements, the dynamics expect {self.nx}")
        if ca.MX(self.params).numel() != self.np_:
            raise ConfigError(f"phase '{self.name}': params has {ca.MX(self.params).numel()} "
                              f"elements, the dynamics expect {self.np_}")
        if ca.MX(self.duration).numel() != 1:
            raise ConfigError(f"phase '{self.name}': duration must be a scalar expression")
        self.scale_vector()


def call_dynamics(fn: ca.Function, x: Any, p: Any) -> list[Any]:
    """Call a (x[, p]) function, ignoring ``p`` when it takes only the state."""
    # Function.call always returns a list, also for single-output functions.
    return list(fn.call([x, p] if fn.n_in() > 1 else [x]))


def sx_dynamics(dynamics: ca.Function) -> ca.Function:
    """The dynamics as an SX Function (expanded if given as MX), so per-interval functions are
    SX; returns the input unchanged if it cannot be expanded."""
    if dynamics.is_a("SXFunction"):
        return dynamics
    try:
        return dynamics.expand()
    except RuntimeError:
        return dynamics


def single_output(fn: ca.Function, index: int) -> ca.Function:
    """``fn`` restricted to output ``index`` (SX when possible), so mapped evaluations and their
    derivatives do not carry the other outputs."""
    dyn = sx_dynamics(fn)
    sym = ca.SX if dyn.is_a("SXFunction") else ca.MX
    ins = [sym.sym(dyn.name_in(i), dyn.sparsity_in(i)) for i in range(dyn.n_in())]
    out = dyn.call(ins)[index]
    return ca.Function(
        f"{fn.name()}_{fn.name_out(index)}", ins, [out], dyn.name_in(), [fn.name_out(index)]
    )


def output_index(fn: ca.Function, name: str) -> int:
    """Index of a named output of ``fn`` ('xdot' is also accepted for output 0)."""
    names = fn.name_out()
    if name in names:
        return names.index(name)
    if name == "xdot":
        return 0
    raise ConfigError(
        f"dynamics '{fn.name()}' has no output '{name}'; outputs: {', '.join(names)}"
    )


class Transcription(Protocol):
    """Strategy that turns a :class:`Phase` into NLP variables and constraints."""

    def discretize(self, problem: NlpProblem, phase: Phase) -> DiscretePhase: ...


class DiscretePhase:
    """A phase after transcription: symbolic node values plus numeric helpers.

    Attributes:
        phase: the continuous phase.
        fractions: interval fractions of the duration (N,).
        node_times: (N+1) x 1 MX, times from the phase start [s].
        node_states: nx x (N+1) MX, unscaled states at the nodes.
        final_state: nx x 1 MX, the state at the end of the phase.
        interval_function: the per-interval SX function (before ``map``), for inspection or
            code generation.
    """

    def __init__(
        self,
        *,
        phase: Phase,
        fractions: FloatArray,
        node_states: ca.MX,
        point_taus: FloatArray,
        point_states: ca.MX,
        point_kinds: NDArray[np.str_],
        sampler: Callable[[NlpSolution, int], tuple[FloatArray, FloatArray]],
        interval_function: ca.Function,
        state_variables: tuple[str, ...],
        guess_setter: Callable[[NlpProblem, Callable[[FloatArray], FloatArray]], None],
        problem: NlpProblem | None = None,
    ) -> None:
        self.phase = phase
        self._problem = problem
        self.fractions = np.asarray(fractions, dtype=float)
        breaks = np.concatenate([[0.0], np.cumsum(self.fractions)])
        breaks[-1] = 1.0
        self.breakpoints = breaks
        self.node_times: ca.MX = phase.duration * ca.DM(breaks)
        self.node_states: ca.MX = node_states
        self.final_state: ca.MX = node_states[:, -1]
        self.point_taus = np.asarray(point_taus, dtype=float)
        self._point_states = point_states
        self._point_kinds = point_kinds
        self._sampler = sampler
        self.interval_function = interval_function
        self.state_variables = state_variables
        self._guess_setter = guess_setter
        self._output_cache: dict[tuple[str, str], ca.MX] = {}

    @property
    def intervals(self) -> int:
        return int(self.fractions.size)

    @property
    def duration(self) -> ca.MX:
        return self.phase.duration

    def _selection(self, points: str, start: bool = True, end: bool = True) -> NDArray[np.bool_]:
        if points == "all":
            sel = np.ones(self._point_kinds.size, dtype=bool)
        elif points == "nodes":
            sel = self._point_kinds == "node"
        elif points == "collocation":
            sel = self._point_kinds == "collocation"
            if not sel.any():
                raise ConfigError(f"phase '{self.phase.name}' has no collocation points")
        else:
            raise ConfigError(f"points must be one of {POINT_SETS}, got '{points}'")
        sel = sel.copy()
        # The first and last entries are always the phase's start and end nodes.
        if not start:
            sel[0] = False
        if not end:
            sel[-1] = False
        if not sel.any():
            raise ConfigError(f"phase '{self.phase.name}': no points selected")
        return sel

    def point_states(self, points: str = "all", *, start: bool = True, end: bool = True) -> ca.MX:
        """nx x M states at the selected points, in time order (``start``/``end``: include the
        phase's first/last node)."""
        idx = np.flatnonzero(self._selection(points, start, end)).tolist()
        return self._point_states[:, idx]

    def point_times(self, points: str = "all", *, start: bool = True, end: bool = True) -> ca.MX:
        """M x 1 times [s] from the phase start of the selected points."""
        taus = self.point_taus[self._selection(points, start, end)]
        return self.phase.duration * ca.DM(taus)

    def outputs(
        self, name: str | ca.Function, *, points: str = "all", start: bool = True, end: bool = True
    ) -> ca.MX:
        """A named output of ``dynamics`` (or any ``(x[, p]) -> y`` Function) at the points.

        'all' = every node, and for collocation also every interior collocation point: the set
        on which path constraints are imposed. ``start=False``/``end=False`` drop the phase's
        first/last node, e.g. when a point constraint at liftoff already fixes the same
        quantity (a duplicated active row makes the constraint Jacobian rank deficient).
        Returns a k x M MX (k the output's size).
        """
        key = (name if isinstance(name, str) else f"<fn:{name.name()}:{id(name)}>",
               f"{points}:{start}:{end}")
        if key in self._output_cache:
            return self._output_cache[key]
        if isinstance(name, str):
            fn = single_output(self.phase.dynamics, output_index(self.phase.dynamics, name))
        else:
            fn = name
        states = self.point_states(points, start=start, end=end)
        m = states.size2()
        inputs = [states]
        if fn.n_in() > 1:
            inputs.append(ca.repmat(ca.MX(self.phase.params), 1, m))
        if self._problem is not None:
            result = self._problem.map_block(fn, m, inputs)[0]
        else:
            result = fn.map(m).call(inputs)[0]
        self._output_cache[key] = result
        return result

    def map_points(
        self,
        fn: ca.Function,
        *extra: ca.MX,
        points: str = "all",
        start: bool = True,
        end: bool = True,
    ) -> list[ca.MX]:
        """Evaluate ``fn(x, p, *extra)`` at every selected point; returns its outputs (k x M).

        ``extra`` are column expressions repeated at every point (e.g. the foot position, the
        decision vector). The evaluation is registered with the problem as a mapped block,
        so the structured derivatives cover it (cheaper than ``fn.map(M)`` by hand).
        """
        states = self.point_states(points, start=start, end=end)
        m = states.size2()
        inputs = [states]
        if fn.n_in() > 1:
            inputs.append(ca.repmat(ca.MX(self.phase.params), 1, m))
        inputs += [ca.repmat(ca.MX(e), 1, m) for e in extra]
        if len(inputs) != fn.n_in():
            raise ConfigError(
                f"map_points: '{fn.name()}' takes {fn.n_in()} inputs, got x, p and "
                f"{len(extra)} extra"
            )
        if self._problem is not None:
            return self._problem.map_block(fn, m, inputs)
        return list(fn.map(m).call(inputs))

    def path_constraint(
        self,
        problem: NlpProblem,
        name: str,
        output: str | ca.Function,
        *,
        lower: ArrayLike = -np.inf,
        upper: ArrayLike = np.inf,
        scale: ArrayLike = 1.0,
        component: int | None = None,
        points: str = "all",
        start: bool = True,
        end: bool = True,
    ) -> None:
        """``lower <= output <= upper`` at every point of ``points`` (kind 'path').

        ``component`` picks one row of a vector output (e.g. 2 for the z of a 3-vector).
        Bounds/scale are scalars or per output row (k,), repeated over the points.
        ``start``/``end`` as in :meth:`outputs`.
        """
        values = self.outputs(output, points=points, start=start, end=end)
        if component is not None:
            values = values[component, :]
        k = values.size1()

        def per_point(v: ArrayLike) -> ArrayLike:
            arr = np.asarray(v, dtype=float)
            if arr.ndim == 0 or arr.size != k:
                return arr  # scalar, or already one value per element
            return np.tile(arr.reshape(k, 1), (1, values.size2()))

        problem.constraint(
            name, values, lower=per_point(lower), upper=per_point(upper),
            scale=per_point(scale), kind="path",
        )

    def set_state_guess(
        self, problem: NlpProblem, state_guess: StateGuess = None, *, simulate: bool = False
    ) -> None:
        """(Re)set the guesses of this phase's state variables.

        ``state_guess`` as in :class:`Phase` (None: the phase's own ``state_guess``). With
        ``simulate=True``, or when neither is given, the dynamics are forward-simulated from
        ``x0`` at the problem's current guesses: call again after changing parameter guesses.
        """
        guess = self.phase.state_guess if state_guess is None else state_guess
        if simulate or guess is None:
            fn = simulate_guess(problem, self.phase)
        elif callable(guess):
            user = guess

            def fn(taus: FloatArray) -> FloatArray:
                return np.array([np.asarray(user(float(t)), dtype=float).reshape(-1)
                                 for t in taus]).T
        else:
            fn = _interpolating(np.asarray(guess, dtype=float), self.breakpoints, self.phase)
        self._guess_setter(problem, fn)

    def trajectory(self, solution: NlpSolution, *, samples_per_interval: int = 4) -> dict[str, Any]:
        """Numeric trajectory of a solution, for plots and re-simulation checks.

        Returns 't' (M,) [s from phase start], 'x' (M, nx), 'node_t' (N+1,), 'node_x'
        (N+1, nx), 'params' (np,), 'duration' [s], and every output of the dynamics by name
        ('xdot' for output 0), each (M,) for scalars or (M, k).
        """
        if samples_per_interval < 1:
            raise ConfigError("samples_per_interval must be >= 1")
        t, x = self._sampler(solution, samples_per_interval)
        params = solution.value(self.phase.params).reshape(-1)
        out: dict[str, Any] = {
            "t": t,
            "x": x,
            "node_t": solution.value(self.node_times).reshape(-1),
            "node_x": solution.value(self.node_states).T,
            "params": params,
            "duration": float(solution.value(self.phase.duration).reshape(-1)[0]),
        }
        out.update(evaluate_outputs(self.phase.dynamics, x, params))
        return out

    def resimulate(
        self, solution: NlpSolution, *, rtol: float = 1e-9, atol: float = 1e-11
    ) -> dict[str, Any]:
        """Re-simulate the solution's phase with an adaptive implicit integrator.

        Starts from the solution's ``x0`` expression with its parameters and duration, and
        compares with the NLP node states. Returns 'node_t' (N+1,), 'x' (N+1, nx) simulated,
        'x_nlp' (N+1, nx), 'error' (max over nodes and states of |x_nlp - x_sim| / state_scale),
        'final_error' (the same at the last node) and 'success' (integration reached the end).
        """
        x0 = solution.value(self.phase.x0).reshape(-1)
        params = solution.value(self.phase.params).reshape(-1) if self.phase.np_ else np.zeros(0)
        duration = float(solution.value(self.phase.duration).reshape(-1)[0])
        node_t = np.clip(self.breakpoints * duration, 0.0, duration)
        sim = integrate_phase(self.phase, x0, params, duration, rtol=rtol, atol=atol)
        x_sim = np.asarray(sim.sol(np.minimum(node_t, sim.t[-1])), dtype=float).T
        x_nlp = solution.value(self.node_states).T
        dev = np.abs(x_nlp - x_sim) / self.phase.scale_vector()
        return {
            "node_t": node_t,
            "x": x_sim,
            "x_nlp": x_nlp,
            "error": float(dev.max()),
            "final_error": float(dev[-1].max()),
            "success": bool(sim.success),
        }


def evaluate_outputs(dynamics: ca.Function, x: FloatArray, params: FloatArray) -> dict[str, FloatArray]:
    """Every output of ``dynamics`` at the rows of ``x`` (M, nx), keyed by output name."""
    m = x.shape[0]
    mapped = dynamics.map(m)
    values = call_dynamics(mapped, x.T, np.tile(params.reshape(-1, 1), (1, m)))
    result: dict[str, FloatArray] = {}
    for i, name in enumerate(dynamics.name_out()):
        key = "xdot" if i == 0 else name
        arr = np.array(values[i], dtype=float).T
        result[key] = arr[:, 0] if arr.shape[1] == 1 else arr
    return result


def _interpolating(
    nodes: FloatArray, breakpoints: FloatArray, phase: Phase
) -> Callable[[FloatArray], FloatArray]:
    if nodes.shape != (breakpoints.size, phase.nx):
        raise ConfigError(
            f"phase '{phase.name}': state_guess must be (N+1) x nx = "
            f"{breakpoints.size} x {phase.nx}, got {nodes.shape}"
        )

    def fn(taus: FloatArray) -> FloatArray:
        return np.array([np.interp(taus, breakpoints, nodes[:, i]) for i in range(phase.nx)])

    return fn


def integrate_phase(
    phase: Phase,
    x0: ArrayLike,
    params: ArrayLike,
    duration: float,
    *,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    t_eval: ArrayLike | None = None,
) -> Any:
    """Adaptive implicit (Radau, exact Jacobian) integration of the phase dynamics.

    Returns scipy's ``OdeResult`` with ``dense_output``; stiff dynamics are fine. Check
    ``.success``: integration may stop early if the state leaves the model's domain.
    """
    from scipy.integrate import solve_ivp

    dyn = sx_dynamics(phase.dynamics)
    sym = ca.SX if dyn.is_a("SXFunction") else ca.MX
    xs = sym.sym("x", phase.nx)
    p = ca.DM(np.asarray(params, dtype=float).reshape(-1, 1)) if phase.np_ else ca.DM(0, 1)
    xdot = call_dynamics(dyn, xs, p)[0]
    f = ca.Function("f", [xs], [xdot])
    jac = ca.Function("J", [xs], [ca.jacobian(xdot, xs)])
    return solve_ivp(
        lambda _t, y: np.array(f(y)).reshape(-1),
        (0.0, float(duration)),
        np.asarray(x0, dtype=float).reshape(-1),
        method="Radau",
        jac=lambda _t, y: np.array(jac(y)),
        dense_output=True,
        rtol=rtol,
        atol=atol,
        t_eval=None if t_eval is None else np.asarray(t_eval, dtype=float),
    )


def simulate_guess(
    problem: NlpProblem, phase: Phase, *, rtol: float = 1e-6, atol: float = 1e-9
) -> Callable[[FloatArray], FloatArray]:
    """Forward-simulate the phase at the problem's current guesses (implicit Radau, so stiff
    dynamics are fine) and return ``taus -> states (nx x len(taus))``.

    If the simulation fails part-way (e.g. the guess leaves the model's domain) the last good
    state is held, with a warning: a poor guess is still a guess.
    """
    x0 = problem.guess_value(phase.x0).reshape(-1)
    params = problem.guess_value(phase.params).reshape(-1) if phase.np_ else np.zeros(0)
    duration = float(problem.guess_value(phase.duration).reshape(-1)[0])
    if not duration > 0:
        raise ConfigError(f"phase '{phase.name}': guessed duration must be positive, got {duration}")
    sol = integrate_phase(phase, x0, params, duration, rtol=rtol, atol=atol)
    t_end = float(sol.t[-1])
    if not sol.success:
        warnings.warn(
            f"phase '{phase.name}': guess simulation stopped at t={t_end:.4g} s of "
            f"{duration:.4g} s ({sol.message}); holding the last state",
            stacklevel=2,
        )

    def fn(taus: FloatArray) -> FloatArray:
        times = np.minimum(np.asarray(taus, dtype=float) * duration, t_end)
        return np.asarray(sol.sol(times), dtype=float).reshape(phase.nx, -1)

    return fn
