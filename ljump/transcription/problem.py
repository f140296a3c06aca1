"""Named-term NLP builder on CasADi/IPOPT.

:class:`NlpProblem` collects *named* decision variables, parameters, constraints and objective
terms, builds one IPOPT solver (exact Hessian by default) and returns an :class:`NlpSolution`
that reports every term by name: value, bounds, activity, multiplier and the sensitivity of the
optimal objective to each bound.

Scaling. A variable declared with ``scale=s`` is stored in the NLP as ``z = x / s``; the
expression returned to the user is the unscaled ``x = s * z``, so user code never sees the
scaling. A constraint declared with ``scale=s`` enters IPOPT as ``g / s`` with bounds divided by
``s``. All values, bounds and multipliers reported in results are unscaled (user units).

Multiplier convention (used by :class:`TermResult` and :attr:`NlpSolution.lam_g`): the
Lagrangian is ``L = F + lam^T g`` where ``F`` is the *minimized* total objective (terms with
``sense="max"`` negated) and ``g`` the unscaled constraint. ``lam > 0`` means the upper bound is
active, ``lam < 0`` the lower bound; then ``dF*/d(active bound) = -lam``. The user-facing
sensitivity :meth:`NlpSolution.bound_sensitivity` converts this to the objective *in the sense
the user wrote it* (see :attr:`NlpSolution.sense`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ljump.errors import ConfigError, InfeasibleError, LjumpError, SolverError
from ljump.threads import one_thread
from ljump.transcription.structured import (
    FunctionHook,
    MappedBlock,
    structured_hessian,
    structured_jacobian,
)

FloatArray = NDArray[np.float64]
Shape = tuple[int, int]

CONSTRAINT_KINDS = ("point", "path", "defect")
"""Allowed ``kind`` values of :meth:`NlpProblem.constraint` (reporting only; all are IPOPT rows)."""

DERIVATIVE_MODES = ("structured", "casadi")
"""Allowed ``derivatives`` values of :class:`NlpProblem` (exact derivative assembly)."""

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected",)

DEFAULT_IPOPT_OPTIONS: dict[str, Any] = {
    "print_level": 0,
    "sb": "yes",  # suppress the IPOPT banner
    "tol": 1e-8,
    "max_iter": 3000,
    "linear_solver": "mumps",
    "hessian_approximation": "exact",
    # MUMPS' default MC64 permuting scaling cost ~1-2 s per 30 iterations on a 2000-variable
    # Long Jump stance NLP (more than all derivative evaluations); the variables and rows are
    # already scaled by the user, so a cheap row/column scaling is enough.
    "mumps_permuting_scaling": 0,
    "mumps_scaling": 8,
}
"""IPOPT options used unless overridden by ``solve(ipopt_options=...)``."""

WARM_START_IPOPT_OPTIONS: dict[str, Any] = {
    "warm_start_init_point": "yes",
    # Small pushes keep IPOPT from moving a good primal-dual guess back into the interior.
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    # Starting near the solution, a large barrier parameter would pull the iterate away again.
    # 1e-9 (about the final barrier for tol 1e-8) makes a warm start a few Newton steps: thrust
    # re-solves 6.0 -> 6.1 m/s in 3 iterations instead of 10, bound changes in 3-6 instead of
    # 5-27 (same optima, both transcriptions).
    "mu_init": 1e-9,
}
"""IPOPT options added when ``solve(warm_start=...)`` is used (user options still win)."""

ACTIVE_TOL = 1e-6
"""A bound counts as active when the scaled row is within this distance of it (relative to
``max(1, |bound|)`` in scaled units)."""

STATS_KEYS = (
    "return_status",
    "success",
    "iter_count",
    "t_wall_total",
    "t_proc_total",
    "t_wall_nlp_f",
    "t_wall_nlp_g",
    "t_wall_nlp_grad_f",
    "t_wall_nlp_jac_g",
    "t_wall_nlp_hess_l",
    "n_call_nlp_f",
    "n_call_nlp_g",
    "n_call_nlp_grad_f",
    "n_call_nlp_jac_g",
    "n_call_nlp_hess_l",
    "unified_return_status",
)


def _shape_of(size: int | Shape) -> Shape:
    if isinstance(size, (int, np.integer)):
        if size < 1:
            raise ConfigError(f"size must be >= 1, got {size}")
        return (int(size), 1)
    rows, cols = (int(size[0]), int(size[1]))
    if rows < 1 or cols < 1:
        raise ConfigError(f"shape must be positive, got {size}")
    return (rows, cols)


def broadcast_values(value: ArrayLike, shape: Shape, what: str) -> FloatArray:
    """Broadcast ``value`` onto a ``shape`` matrix and return it flattened column-major.

    Accepts a scalar, an array of ``shape``, a flat array of ``rows*cols`` elements (already
    column-major), or for matrices a length-``rows`` vector repeated over the columns (e.g. one
    scale per state, applied at every node).
    """
    rows, cols = shape
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(rows * cols, float(arr))
    if arr.shape == (rows, cols):
        return arr.flatten(order="F")
    flat = arr.reshape(-1)
    if flat.size == rows * cols:
        return flat.copy()
    if cols > 1 and flat.size == rows:
        return np.tile(flat, cols)
    raise ConfigError(f"{what}: cannot broadcast an array of shape {arr.shape} onto {shape}")


@dataclass
class _Variable:
    name: str
    shape: Shape
    symbol: ca.MX  # scaled NLP variable z (flat column)
    expr: ca.MX  # unscaled user expression, shape `shape`
    lower: FloatArray  # unscaled, flat
    upper: FloatArray
    scale: FloatArray
    guess: FloatArray


@dataclass
class _Parameter:
    name: str
    shape: Shape
    symbol: ca.MX
    expr: ca.MX
    value: FloatArray


@dataclass
class _Constraint:
    name: str
    kind: str
    shape: Shape
    expr: ca.MX  # unscaled, flat column
    lower: FloatArray  # unscaled, flat
    upper: FloatArray
    scale: FloatArray
    offset: int = 0  # first row in g


@dataclass
class _Objective:
    name: str
    expr: ca.MX
    weight: float
    sense: str


@dataclass(frozen=True)
class TermResult:
    """One named constraint (or variable bound) at the solution, in user (unscaled) units.

    Attributes:
        name: the term's name.
        kind: 'point', 'path', 'defect' for constraints, 'bound' for a variable's box bounds.
        value: the expression's value, flat column-major.
        lower, upper: the bounds (``-inf``/``inf`` when absent).
        multiplier: ``lam`` with ``L = F + lam^T g`` (``F`` the minimized total objective,
            ``g`` unscaled): positive at an active upper bound, negative at an active lower
            bound; ``dF*/d(active bound) = -lam``.
        active: element within tolerance of a bound (scaled units, see ``ACTIVE_TOL``).
        max_violation: largest bound violation in user units (0 if feasible).
    """

    name: str
    kind: str
    value: FloatArray
    lower: FloatArray
    upper: FloatArray
    multiplier: FloatArray
    active: NDArray[np.bool_]
    max_violation: float


@dataclass(frozen=True)
class NlpSolution:
    """The result of :meth:`NlpProblem.solve` (also when IPOPT did not converge).

    Attributes:
        success: IPOPT reported 'Solve_Succeeded' or 'Solved_To_Acceptable_Level'.
        status: IPOPT's return_status string.
        iterations: IPOPT iteration count.
        solve_time: wall time of the IPOPT call [s] (``t_wall_total``).
        objective: the total objective in the user's sense (see ``sense``).
        sense: 'max' if every objective term is maximized (then ``objective = sum w*expr`` is
            the maximized quantity), else 'min' (``objective = sum +-w*expr``, max terms negated).
        variables: variable name -> unscaled value (shape as declared; vectors are 1-D).
        constraints: constraint name -> :class:`TermResult`.
        bounds: variable name -> :class:`TermResult` of its box bounds (kind 'bound').
        objectives: objective term name -> the term's unweighted expression value.
        parameters: parameter name -> value used in this solve.
        stats: IPOPT timing/count statistics plus 'build_time' [s] and 'linear_solver'.
        x, lam_x, lam_g: raw scaled primal/dual vectors (for warm starts).
    """

    success: bool
    status: str
    iterations: int
    solve_time: float
    objective: float
    sense: str
    variables: dict[str, FloatArray]
    constraints: dict[str, TermResult]
    bounds: dict[str, TermResult]
    objectives: dict[str, float]
    parameters: dict[str, FloatArray]
    stats: dict[str, Any]
    x: FloatArray
    lam_x: FloatArray
    lam_g: FloatArray
    problem_name: str = ""
    _evaluate: Callable[[ca.MX], FloatArray] | None = field(default=None, repr=False, compare=False)
    _lam_p: FloatArray | None = field(default=None, repr=False, compare=False)
    _param_slices: dict[str, slice] = field(default_factory=dict, repr=False, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        # The evaluator closes over the CasADi problem: drop it so solutions can be pickled
        # (e.g. sent between sweep workers); value() is then unavailable, warm starts work.
        state = dict(self.__dict__)
        state["_evaluate"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for key, val in state.items():
            object.__setattr__(self, key, val)

    def value(self, expr: ca.MX | float) -> FloatArray:
        """Evaluate any expression of the problem's variables/parameters at the solution.

        Returns a 2-D array of the expression's shape (scalars give shape (1, 1)).
        """
        if self._evaluate is None:
            raise LjumpError("this solution is not attached to a problem; cannot evaluate")
        return self._evaluate(expr)

    def _user_sign(self) -> float:
        # F is minimized; the user's objective J is -F for a pure maximization.
        return -1.0 if self.sense == "max" else 1.0

    def bound_sensitivity(self, name: str) -> FloatArray:
        """d(objective, in the user's sense)/d(bound) for each element of a constraint or variable.

        For an element whose upper (lower) bound is active this is the derivative of the optimal
        ``objective`` with respect to that upper (lower) bound, in user units (scaling already
        accounted for). For an equality (lower == upper) it is the derivative with respect to the
        common value. Inactive elements give 0 (up to IPOPT's complementarity tolerance).
        Example: maximizing span subject to ``leg_length <= 1.0``, a value of 9.7 means the span
        grows 9.7 m per m of extra allowed leg length.
        """
        term = self.constraints.get(name) or self.bounds.get(name)
        if term is None:
            raise ConfigError(
                f"no constraint or variable named '{name}'; known: "
                + ", ".join(sorted([*self.constraints, *self.bounds]))
            )
        return self._user_sign() * (-term.multiplier)

    def parameter_sensitivity(self, name: str) -> FloatArray:
        """d(objective, user's sense)/d(parameter) at the solution (gradient of the Lagrangian).

        Useful when a bound is written as a parameter (``g(x) - p <= 0``).
        """
        if self._lam_p is None or name not in self._param_slices:
            raise ConfigError(f"no parameter named '{name}'")
        return self._user_sign() * self._lam_p[self._param_slices[name]]

    def violated(self, tol: float = 1e-6) -> list[tuple[str, float]]:
        """Names and violations (user units) of terms violated by more than ``tol``, worst first."""
        items = [(t.name, t.max_violation) for t in self.constraints.values()]
        items += [(t.name, t.max_violation) for t in self.bounds.values()]
        return sorted([it for it in items if it[1] > tol], key=lambda it: -it[1])

    def raise_for_status(self) -> None:
        """Raise if the solve failed: InfeasibleError for infeasibility, SolverError otherwise.

        The one-line message gives the problem, the IPOPT status and the violated terms by name.
        """
        if self.success:
            return
        viol = self.violated()
        where = (
            "violated: " + ", ".join(f"{n} (by {v:.3g})" for n, v in viol[:8])
            if viol
            else "no constraint violated"
        )
        msg = (
            f"NLP '{self.problem_name}' failed with status {self.status} after "
            f"{self.iterations} iterations; {where}"
        )
        if self.status in INFEASIBLE_STATUSES:
            raise InfeasibleError(msg)
        raise SolverError(msg)


class NlpProblem:
    """A named-term NLP: variables, parameters, constraints and objective terms, solved by IPOPT.

    Build once, solve many times: the IPOPT solver is created at the first :meth:`solve` and
    cached; changing guesses, bounds (:meth:`set_bounds`) or parameter values does not rebuild
    it. Adding a term after a solve invalidates the cache.
    """

    def __init__(
        self,
        name: str,
        *,
        show_eval_warnings: bool = False,
        expand: bool = False,
        derivatives: str = "structured",
    ) -> None:
        """Args:
            name: problem name (messages, solver name).
            show_eval_warnings: let CasADi print NaN/Inf evaluation warnings (IPOPT recovers
                from such trial points by backtracking, so they are silenced by default).
            expand: expand the MX NLP to SX when building the solver (no code generation).
                Slower to build and larger in memory, but derivative evaluations are much
                faster (about 15x for the Hessian of a 40-interval Long Jump stance). Can be
                changed between solves (``problem.expand = True``); each setting is cached.
            derivatives: 'structured' (default) assembles the exact constraint Jacobian and
                Hessian of the Lagrangian from per-call SX derivatives of the blocks registered
                with :meth:`map_block` (see ``structured.py``), falling back to CasADi's when
                the structure does not allow it; 'casadi' always uses CasADi's automatic MX
                derivatives. Both are exact; 'structured' is ~3x faster for collocation.
        """
        if derivatives not in DERIVATIVE_MODES:
            raise ConfigError(
                f"derivatives '{derivatives}' not allowed; use one of {DERIVATIVE_MODES}"
            )
        self.derivatives = derivatives
        self.derivative_hook: FunctionHook | None = None
        """Optional replacement of each per-call derivative Function (local Jacobian/Hessian
        of a mapped block) before it is mapped, e.g. a code-generated, compiled equivalent."""
        self._blocks: list[MappedBlock] = []
        self.name = name
        self.show_eval_warnings = show_eval_warnings
        self.expand = expand
        self._variables: dict[str, _Variable] = {}
        self._parameters: dict[str, _Parameter] = {}
        self._constraints: dict[str, _Constraint] = {}
        self._objectives: dict[str, _Objective] = {}
        self._solvers: dict[str, ca.Function] = {}
        self._build_time: dict[str, float] = {}
        self._eval_cache: ca.Function | None = None
        self._lam_p_fn: ca.Function | None = None

    # ------------------------------------------------------------------ declaration
    def _check_new_name(self, name: str) -> None:
        if not name:
            raise ConfigError("term names must be non-empty")
        for table, what in (
            (self._variables, "variable"),
            (self._parameters, "parameter"),
            (self._constraints, "constraint"),
            (self._objectives, "objective"),
        ):
            if name in table:
                raise ConfigError(f"NLP '{self.name}': duplicate name '{name}' (already a {what})")
        self._invalidate()

    def _invalidate(self) -> None:
        self._solvers.clear()
        self._build_time.clear()
        self._eval_cache = None
        self._lam_p_fn = None

    def variable(
        self,
        name: str,
        size: int | Shape = 1,
        *,
        lower: ArrayLike = -math.inf,
        upper: ArrayLike = math.inf,
        scale: ArrayLike = 1.0,
        guess: ArrayLike = 0.0,
    ) -> ca.MX:
        """Declare a decision variable and return its UNSCALED expression (shape ``size``).

        ``lower``/``upper``/``guess`` are in user units; the NLP variable is ``value/scale``
        (choose ``scale`` ~ the variable's typical magnitude, e.g. 1e3 for k_s in N/m).
        ``size`` may be an int (column vector) or ``(rows, cols)``; per-element arrays are
        accepted column-major, and for matrices a per-row vector is repeated over the columns.
        """
        self._check_new_name(name)
        shape = _shape_of(size)
        n = shape[0] * shape[1]
        scale_v = broadcast_values(scale, shape, f"variable '{name}' scale")
        if np.any(scale_v <= 0) or not np.all(np.isfinite(scale_v)):
            raise ConfigError(f"variable '{name}': scale must be positive and finite")
        lower_v = broadcast_values(lower, shape, f"variable '{name}' lower")
        upper_v = broadcast_values(upper, shape, f"variable '{name}' upper")
        if np.any(lower_v > upper_v):
            raise ConfigError(f"variable '{name}': lower bound above upper bound")
        symbol = ca.MX.sym(name, n)
        flat = symbol * ca.DM(scale_v)
        expr = ca.reshape(flat, shape[0], shape[1]) if shape[1] > 1 else flat
        self._variables[name] = _Variable(
            name, shape, symbol, expr, lower_v, upper_v, scale_v,
            broadcast_values(guess, shape, f"variable '{name}' guess"),
        )
        return expr

    def parameter(self, name: str, size: int | Shape = 1, value: ArrayLike = 0.0) -> ca.MX:
        """Declare an NLP parameter (fixed during a solve, changeable without rebuilding)."""
        self._check_new_name(name)
        shape = _shape_of(size)
        symbol = ca.MX.sym(name, shape[0] * shape[1])
        expr = ca.reshape(symbol, shape[0], shape[1]) if shape[1] > 1 else symbol
        self._parameters[name] = _Parameter(
            name, shape, symbol, expr, broadcast_values(value, shape, f"parameter '{name}'")
        )
        return expr

    def constraint(
        self,
        name: str,
        expr: ca.MX,
        *,
        lower: ArrayLike = -math.inf,
        upper: ArrayLike = math.inf,
        scale: ArrayLike = 1.0,
        kind: str = "point",
    ) -> None:
        """Add ``lower <= expr <= upper`` (user units); IPOPT sees ``expr/scale``.

        ``expr`` may be a vector or matrix (bounds scalar or per element, column-major).
        ``kind`` ('point', 'path', 'defect') is for reporting.
        """
        if kind not in CONSTRAINT_KINDS:
            raise ConfigError(
                f"constraint '{name}': kind '{kind}' not allowed; use one of {CONSTRAINT_KINDS}"
            )
        self._check_new_name(name)
        expr = ca.MX(expr)
        shape = (expr.size1(), expr.size2())
        if shape[0] * shape[1] == 0:
            raise ConfigError(f"constraint '{name}': empty expression")
        lower_v = broadcast_values(lower, shape, f"constraint '{name}' lower")
        upper_v = broadcast_values(upper, shape, f"constraint '{name}' upper")
        scale_v = broadcast_values(scale, shape, f"constraint '{name}' scale")
        if np.any(scale_v <= 0) or not np.all(np.isfinite(scale_v)):
            raise ConfigError(f"constraint '{name}': scale must be positive and finite")
        if np.any(lower_v > upper_v):
            raise ConfigError(f"constraint '{name}': lower bound above upper bound")
        self._constraints[name] = _Constraint(
            name, kind, shape, ca.vec(expr), lower_v, upper_v, scale_v
        )

    def objective(
        self, name: str, expr: ca.MX, *, weight: float = 1.0, sense: str = "min"
    ) -> None:
        """Add a scalar objective term; the minimized total is ``sum(+-weight*expr)``.

        ``sense='max'`` negates the term. If every term is maximized, solutions report the
        maximized quantity ``sum(weight*expr)`` as ``objective`` (``sense == 'max'``).
        """
        if sense not in ("min", "max"):
            raise ConfigError(f"objective '{name}': sense must be 'min' or 'max', got '{sense}'")
        expr = ca.MX(expr)
        if expr.numel() != 1:
            raise ConfigError(f"objective '{name}': expression must be scalar, got {expr.shape}")
        if not math.isfinite(weight):
            raise ConfigError(f"objective '{name}': weight must be finite")
        self._check_new_name(name)
        self._objectives[name] = _Objective(name, expr, float(weight), sense)

    def map_block(
        self, fn: ca.Function, n: int, inputs: list[ca.MX], parallelization: str = "serial"
    ) -> list[ca.MX]:
        """Evaluate ``fn.map(n)(*inputs)`` and register it as a structured block.

        ``inputs`` are horizontally concatenated per-call inputs (e.g. nx x n node states,
        ``repmat(p, 1, n)``). Returns the mapped outputs. Registered blocks let the solver
        assemble the exact Hessian from one small per-call Hessian (``hessian='structured'``);
        using the outputs in nonlinear ways is allowed (the solver then falls back).
        """
        mapped = fn.map(n, parallelization)
        ins = [ca.MX(v) for v in inputs]
        outs = list(mapped.call(ins))
        self._blocks.append(MappedBlock(fn, n, tuple(ins), tuple(outs)))
        # No cache invalidation: the outputs only change the NLP once a constraint or objective
        # uses them, and those calls invalidate. Evaluating outputs for reporting between
        # solves therefore does not rebuild the solver.
        return outs

    # ------------------------------------------------------------------ mutation (no rebuild)
    def set_guess(self, name: str, value: ArrayLike) -> None:
        """Set the initial guess (user units) of a variable."""
        var = self._lookup(self._variables, name, "variable")
        var.guess = broadcast_values(value, var.shape, f"guess of '{name}'")

    def set_parameter(self, name: str, value: ArrayLike) -> None:
        """Set a parameter's value for the next solves (no rebuild)."""
        par = self._lookup(self._parameters, name, "parameter")
        par.value = broadcast_values(value, par.shape, f"parameter '{name}'")

    def set_bounds(
        self, name: str, *, lower: ArrayLike | None = None, upper: ArrayLike | None = None
    ) -> None:
        """Change the bounds (user units) of a constraint or variable (no rebuild)."""
        term: _Constraint | _Variable
        if name in self._constraints:
            term = self._constraints[name]
        else:
            term = self._lookup(self._variables, name, "constraint or variable")
        if lower is not None:
            term.lower = broadcast_values(lower, term.shape, f"lower bound of '{name}'")
        if upper is not None:
            term.upper = broadcast_values(upper, term.shape, f"upper bound of '{name}'")
        if np.any(term.lower > term.upper):
            raise ConfigError(f"'{name}': lower bound above upper bound")

    def _lookup(self, table: Mapping[str, Any], name: str, what: str) -> Any:
        if name not in table:
            raise ConfigError(
                f"NLP '{self.name}': no {what} named '{name}'; known: {', '.join(sorted(table))}"
            )
        return table[name]

    # ------------------------------------------------------------------ introspection
    @property
    def variable_names(self) -> list[str]:
        return list(self._variables)

    @property
    def constraint_names(self) -> list[str]:
        return list(self._constraints)

    @property
    def objective_names(self) -> list[str]:
        return list(self._objectives)

    def variable_expr(self, name: str) -> ca.MX:
        """The unscaled expression of a declared variable."""
        return self._lookup(self._variables, name, "variable").expr

    def guess_of(self, name: str) -> FloatArray:
        """Current guess (user units) of a variable, shaped as declared (vectors 1-D)."""
        var = self._lookup(self._variables, name, "variable")
        return _shaped(var.guess, var.shape)

    @property
    def n_variables(self) -> int:
        return sum(v.symbol.numel() for v in self._variables.values())

    @property
    def n_constraints(self) -> int:
        return sum(c.expr.numel() for c in self._constraints.values())

    @property
    def sense(self) -> str:
        objs = list(self._objectives.values())
        return "max" if objs and all(o.sense == "max" for o in objs) else "min"

    # ------------------------------------------------------------------ assembly
    def _symbols(self) -> tuple[list[ca.MX], list[ca.MX]]:
        return (
            [v.symbol for v in self._variables.values()],
            [p.symbol for p in self._parameters.values()],
        )

    def _vectors(self) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX]:
        """x, p, F (minimized total) and scaled g, with constraint row offsets assigned."""
        xs, ps = self._symbols()
        x = ca.vertcat(*xs) if xs else ca.MX(0, 1)
        p = ca.vertcat(*ps) if ps else ca.MX(0, 1)
        total = ca.MX(0)
        for obj in self._objectives.values():
            total += (obj.weight if obj.sense == "min" else -obj.weight) * obj.expr
        rows = []
        offset = 0
        for con in self._constraints.values():
            con.offset = offset
            offset += con.expr.numel()
            rows.append(con.expr / ca.DM(con.scale))
        g = ca.vertcat(*rows) if rows else ca.MX(0, 1)
        return x, p, total, g

    def _diagnose_free_symbols(self) -> None:
        xs, ps = self._symbols()
        terms: list[tuple[str, ca.MX]] = [(c.name, c.expr) for c in self._constraints.values()]
        terms += [(o.name, o.expr) for o in self._objectives.values()]
        for name, expr in terms:
            try:
                ca.Function("check", xs + ps, [expr])
            except RuntimeError as exc:
                raise ConfigError(
                    f"NLP '{self.name}': term '{name}' depends on symbols that are not variables "
                    f"or parameters of this problem ({str(exc).splitlines()[0][:120]})"
                ) from None

    def _solver(self, options: dict[str, Any]) -> tuple[ca.Function, float]:
        key = repr((self.expand, self.derivatives, id(self.derivative_hook),
                    sorted(options.items())))
        if key not in self._solvers:
            start = time.perf_counter()
            x, p, total, g = self._vectors()
            nlp_options: dict[str, Any] = {
                "ipopt": options,
                "print_time": False,
                "record_time": True,
                "error_on_fail": False,
                "show_eval_warnings": self.show_eval_warnings,
                "expand": self.expand,
            }
            used = []
            if self.derivatives == "structured" and not self.expand:
                jac = structured_jacobian(x, p, g, self._blocks, self.derivative_hook)
                if jac is not None:
                    nlp_options["jac_g"] = jac
                    used.append("jacobian")
                if options.get("hessian_approximation", "exact") == "exact":
                    hess = structured_hessian(x, p, total, g, self._blocks,
                                              self.derivative_hook)
                    if hess is not None:
                        nlp_options["hess_lag"] = hess
                        used.append("hessian")
            self._structured_used = tuple(used)
            try:
                solver = ca.nlpsol(
                    f"{self.name}_ipopt",
                    "ipopt",
                    {"x": x, "p": p, "f": total, "g": g},
                    nlp_options,
                )
            except RuntimeError:
                self._diagnose_free_symbols()
                raise
            self._solvers[key] = solver
            self._build_time[key] = time.perf_counter() - start
        return self._solvers[key], self._build_time[key]

    def _evaluator(self) -> ca.Function:
        if self._eval_cache is None:
            xs, ps = self._symbols()
            sym_in = [ca.vertcat(*xs) if xs else ca.MX(0, 1), ca.vertcat(*ps) if ps else ca.MX(0, 1)]
            _, _, total, g = self._vectors()
            self._eval_cache = ca.Function("evaluate", sym_in, [total, g])
        return self._eval_cache

    def _lam_p_function(self) -> ca.Function:
        if self._lam_p_fn is None:
            x, p, total, g = self._vectors()
            lam = ca.MX.sym("lam", g.numel())
            lag = total + ca.dot(lam, g) if g.numel() else total
            self._lam_p_fn = ca.Function("lam_p", [x, p, lam], [ca.gradient(lag, p)])
        return self._lam_p_fn

    def _bounds(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        vars_ = list(self._variables.values())
        cons = list(self._constraints.values())
        lbx = np.concatenate([v.lower / v.scale for v in vars_]) if vars_ else np.zeros(0)
        ubx = np.concatenate([v.upper / v.scale for v in vars_]) if vars_ else np.zeros(0)
        lbg = np.concatenate([c.lower / c.scale for c in cons]) if cons else np.zeros(0)
        ubg = np.concatenate([c.upper / c.scale for c in cons]) if cons else np.zeros(0)
        return lbx, ubx, lbg, ubg

    def _guess_vector(self) -> FloatArray:
        vars_ = list(self._variables.values())
        if not vars_:
            return np.zeros(0)
        return np.concatenate([v.guess / v.scale for v in vars_])

    def _param_vector(self) -> FloatArray:
        pars = list(self._parameters.values())
        return np.concatenate([p.value for p in pars]) if pars else np.zeros(0)

    def guess_value(self, expr: ca.MX | float) -> FloatArray:
        """Evaluate an expression at the current guesses and parameter values (2-D array)."""
        return self._evaluate_at(expr, self._guess_vector(), self._param_vector())

    def _evaluate_at(self, expr: ca.MX | float, x: FloatArray, p: FloatArray) -> FloatArray:
        expr = ca.MX(expr)
        xs, ps = self._symbols()
        try:
            fn = ca.Function("value", xs + ps, [expr])
        except RuntimeError as exc:
            raise ConfigError(
                f"NLP '{self.name}': expression depends on symbols outside this problem "
                f"({str(exc).splitlines()[0][:120]})"
            ) from None
        args: list[FloatArray] = []
        for table, vec in ((self._variables, x), (self._parameters, p)):
            offset = 0
            for item in table.values():
                n = item.symbol.numel()
                args.append(vec[offset : offset + n])
                offset += n
        return np.array(fn(*args), dtype=float).reshape(expr.shape)

    # ------------------------------------------------------------------ solve
    def solve(
        self,
        *,
        ipopt_options: dict[str, Any] | None = None,
        warm_start: NlpSolution | None = None,
    ) -> NlpSolution:
        """Solve with IPOPT and return the :class:`NlpSolution` (never raises on non-convergence).

        ``ipopt_options`` override :data:`DEFAULT_IPOPT_OPTIONS` (e.g. ``{"hessian_approximation":
        "limited-memory"}``). ``warm_start`` starts from a previous solution's primal and dual
        values with IPOPT's warm-start options (the problem structure must be the same). One
        solver is cached per distinct option set, so repeated solves do not rebuild.
        """
        options = dict(DEFAULT_IPOPT_OPTIONS)
        if warm_start is not None:
            options.update(WARM_START_IPOPT_OPTIONS)
        options.update(ipopt_options or {})
        solver, build_time = self._solver(options)
        lbx, ubx, lbg, ubg = self._bounds()
        p = self._param_vector()
        args: dict[str, Any] = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "p": p}
        if warm_start is not None:
            if warm_start.x.size != lbx.size or warm_start.lam_g.size != lbg.size:
                raise ConfigError(
                    f"NLP '{self.name}': warm start has {warm_start.x.size} variables and "
                    f"{warm_start.lam_g.size} constraints, problem has {lbx.size} and {lbg.size}"
                )
            args.update(x0=warm_start.x, lam_x0=warm_start.lam_x, lam_g0=warm_start.lam_g)
        else:
            args["x0"] = self._guess_vector()
        with one_thread():  # IPOPT's MUMPS gains nothing from a second BLAS thread (ljump/threads.py)
            out = solver(**args)
        raw_stats = solver.stats()
        return self._make_solution(out, raw_stats, p, options, build_time)

    def _make_solution(
        self,
        out: Mapping[str, ca.DM],
        raw_stats: Mapping[str, Any],
        p: FloatArray,
        options: Mapping[str, Any],
        build_time: float,
    ) -> NlpSolution:
        x = np.array(out["x"], dtype=float).reshape(-1)
        lam_x = np.array(out["lam_x"], dtype=float).reshape(-1)
        lam_g = np.array(out["lam_g"], dtype=float).reshape(-1)
        total, g_scaled = self._evaluator()(x, p)
        total_f = float(total)
        g_scaled = np.array(g_scaled, dtype=float).reshape(-1)
        lbx, ubx, lbg, ubg = self._bounds()

        constraints: dict[str, TermResult] = {}
        for con in self._constraints.values():
            sl = slice(con.offset, con.offset + con.expr.numel())
            constraints[con.name] = _term(
                con.name, con.kind, g_scaled[sl], lbg[sl], ubg[sl], lam_g[sl], con.scale
            )
        variables: dict[str, FloatArray] = {}
        bounds: dict[str, TermResult] = {}
        offset = 0
        for var in self._variables.values():
            n = var.symbol.numel()
            sl = slice(offset, offset + n)
            offset += n
            variables[var.name] = _shaped(x[sl] * var.scale, var.shape)
            bounds[var.name] = _term(
                var.name, "bound", x[sl], lbx[sl], ubx[sl], lam_x[sl], var.scale
            )
        parameters: dict[str, FloatArray] = {}
        param_slices: dict[str, slice] = {}
        offset = 0
        for par in self._parameters.values():
            n = par.symbol.numel()
            param_slices[par.name] = slice(offset, offset + n)
            parameters[par.name] = _shaped(p[offset : offset + n], par.shape)
            offset += n

        def evaluate(expr: ca.MX | float) -> FloatArray:
            return self._evaluate_at(expr, x, p)

        objectives = {
            name: float(evaluate(obj.expr).reshape(-1)[0]) for name, obj in self._objectives.items()
        }
        lam_p: FloatArray | None = None
        if p.size:
            lam_p = np.array(self._lam_p_function()(x, p, lam_g), dtype=float).reshape(-1)
        stats = {k: raw_stats[k] for k in STATS_KEYS if k in raw_stats}
        stats["build_time"] = build_time
        stats["linear_solver"] = options.get("linear_solver", "mumps")
        stats["hessian_approximation"] = options.get("hessian_approximation", "exact")
        stats["expand"] = self.expand
        stats["structured"] = getattr(self, "_structured_used", ())
        stats["n_variables"] = int(x.size)
        stats["n_constraints"] = int(lam_g.size)
        status = str(raw_stats.get("return_status", "unknown"))
        sense = self.sense
        return NlpSolution(
            success=status in SUCCESS_STATUSES,
            status=status,
            iterations=int(raw_stats.get("iter_count", -1)),
            solve_time=float(raw_stats.get("t_wall_total", float("nan"))),
            objective=-total_f if sense == "max" else total_f,
            sense=sense,
            variables=variables,
            constraints=constraints,
            bounds=bounds,
            objectives=objectives,
            parameters=parameters,
            stats=stats,
            x=x,
            lam_x=lam_x,
            lam_g=lam_g,
            problem_name=self.name,
            _evaluate=evaluate,
            _lam_p=lam_p,
            _param_slices=param_slices,
        )


def _shaped(flat: FloatArray, shape: Shape) -> FloatArray:
    if shape[1] == 1:
        return flat.copy()
    return flat.reshape(shape, order="F")


def _term(
    name: str,
    kind: str,
    scaled_value: FloatArray,
    scaled_lower: FloatArray,
    scaled_upper: FloatArray,
    scaled_lam: FloatArray,
    scale: FloatArray,
) -> TermResult:
    """Build a TermResult from scaled quantities (row r_s = r/scale, so lam = lam_s/scale)."""
    tol_lo = ACTIVE_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(scaled_lower), scaled_lower, 0)))
    tol_up = ACTIVE_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(scaled_upper), scaled_upper, 0)))
    active = (scaled_value - scaled_lower <= tol_lo) | (scaled_upper - scaled_value <= tol_up)
    value = scaled_value * scale
    lower = scaled_lower * scale
    upper = scaled_upper * scale
    viol = np.maximum(np.maximum(lower - value, value - upper), 0.0)
    viol = viol[np.isfinite(viol)]
    return TermResult(
        name=name,
        kind=kind,
        value=value,
        lower=lower,
        upper=upper,
        multiplier=scaled_lam / scale,
        active=active,
        max_violation=float(viol.max()) if viol.size else 0.0,
    )
