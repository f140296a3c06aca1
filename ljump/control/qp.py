"""The whole-body QP: a pure builder (:func:`build_qp`) and a ProxSuite backend (:class:`QpSolver`).

Decision vector ``x = [q̈ (nv); f (3 k per active contact, world axes)]``. With ``S`` selecting the
actuated rows (all but the 6 floating-base rows) the problem is

    min  ½ xᵀ H x + gᵀ x                       (sum of task least-squares terms + regularisation)
    s.t. M_b q̈ + h_b = J_c,bᵀ f                (unactuated floating-base dynamics, 6 rows)
         J_foot q̈ + J̇_foot v = -Kd v_foot      (rigid stance feet, 6 rows per contact)
         friction pyramids, unilateral and total normal force bounds
         -τ_max <= M_a q̈ + h_a - J_c,aᵀ f <= τ_max    (torque limits; τ follows from x)
         q̈_min <= q̈_a <= q̈_max                     (optional joint position limits, below)

so the torques never appear as unknowns, and any solution satisfies
``M q̈ + h = Sᵀ τ + J_cᵀ f`` exactly by construction of τ.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ljump.control.contacts import ContactSet, FootContact
from ljump.control.state import RobotState
from ljump.control.tasks import LeastSquaresTerm, Task
from ljump.errors import ConfigError

#: [s] look-ahead of the joint-range rows: constant q̈ over it keeps a joint inside its range.
LIMIT_HORIZON = 0.05

_LOG = logging.getLogger(__name__)

N_BASE = 6  # floating-base dofs (unactuated rows of the dynamics)


@dataclass(frozen=True, eq=False)
class QpProblem:
    """A dense QP ``min ½xᵀHx + gᵀx, Ax = b, l <= Cx <= u`` and how to read its solution.

    Attributes:
        H, g, A, b, C, l, u: the QP data (ProxSuite's names).
        nv: number of joint accelerations at the head of ``x``.
        contact_names: active contacts, in force-slot order.
        force_slices: per contact, its slice of ``x``.
        torque_matrix, torque_offset: ``τ = torque_matrix @ x + torque_offset`` (actuated rows).
        terms: the task least-squares terms that make up the cost (for reports).
    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    l: np.ndarray  # noqa: E741 - ProxSuite's name
    u: np.ndarray
    nv: int
    contact_names: tuple[str, ...]
    force_slices: tuple[slice, ...]
    torque_matrix: np.ndarray
    torque_offset: np.ndarray
    terms: tuple[LeastSquaresTerm, ...] = field(default=())

    @property
    def n(self) -> int:
        """Number of decision variables."""
        return int(self.H.shape[0])

    @property
    def dims(self) -> tuple[int, int, int]:
        """``(n, n_eq, n_in)``: when these change the solver must be re-initialised."""
        return self.n, int(self.A.shape[0]), int(self.C.shape[0])

    def accelerations(self, x: np.ndarray) -> np.ndarray:
        """Joint accelerations q̈ from a solution [rad/s², base: m/s² local], shape (nv,)."""
        return np.asarray(x[: self.nv])

    def forces(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Per contact, its point forces in world axes [N], shape (k, 3)."""
        return {n: np.asarray(x[s]).reshape(-1, 3) for n, s in zip(self.contact_names, self.force_slices)}

    def torques(self, x: np.ndarray) -> np.ndarray:
        """Actuated joint torques [N m] implied by the solution, shape (nv - 6,)."""
        return self.torque_matrix @ x + self.torque_offset


def build_qp(
    state: RobotState,
    tasks: Iterable[Task],
    contacts: ContactSet | Sequence[FootContact],
    *,
    torque_limits: np.ndarray,
    joint_limits: tuple[np.ndarray, np.ndarray] | None = None,
    limit_horizon: float = LIMIT_HORIZON,
    acceleration_regularization: float = 1e-6,
    force_regularization: float = 1e-6,
    joint_limit_slack_weight: float | None = None,
) -> QpProblem:
    """Assemble the whole-body QP at ``state`` (pure: no solver state, no side effects).

    Args:
        state: kinematics and dynamics of this tick.
        tasks: weighted tasks summed into the cost.
        contacts: the active contacts (their order fixes the force slots).
        torque_limits: |τ| bound per actuated dof [N m], shape (nv - 6,), in Pinocchio v order.
        joint_limits: ``(lower, upper)`` positions of the actuated one-dof joints [rad], each
            (nv - 6,), or ``None``. They become acceleration bounds such that constant q̈ over
            ``limit_horizon`` seconds keeps the joint inside: ``q + v h + ½ q̈ h² ∈ [lower, upper]``.
            Without them the QP would plan through MuJoCo's joint-limit constraints (e.g. a
            straight knee) and its acceleration model would be wrong.
        limit_horizon: ``h`` above [s].
        acceleration_regularization, force_regularization: small diagonal weights that make H
            positive definite [1/(rad/s²)², 1/N²].
        joint_limit_slack_weight: if given (and ``joint_limits`` too), the joint-range rows get
            one slack variable each [rad/s²] at the end of ``x``, penalised with this weight:
            the range bounds become a wish the torque limits may overrule. A running leg near
            the end of its range is the one conflict that makes the rigid QP infeasible, so
            the controller's recovery QP uses this.
    """
    nv = state.nv
    na = nv - N_BASE
    limits = np.asarray(torque_limits, dtype=float)
    if limits.shape != (na,):
        raise ConfigError(f"torque_limits must have shape ({na},), got {limits.shape}")
    contact_list = list(contacts)
    nf = sum(c.n_forces for c in contact_list)
    ns = na if (joint_limits is not None and joint_limit_slack_weight is not None) else 0
    n = nv + nf + ns

    # Cost: sum_t ||W^½ (J q̈ - b)||² expands to ½ xᵀ (2 JᵀWJ) x - (2 JᵀWb)ᵀ x.
    H = np.zeros((n, n))
    g = np.zeros(n)
    terms = tuple(t.least_squares(state) for t in tasks)
    for term in terms:
        wj = term.matrix * term.weights[:, None]
        H[:nv, :nv] += 2.0 * term.matrix.T @ wj
        g[:nv] -= 2.0 * wj.T @ term.target
    H[np.arange(nv), np.arange(nv)] += 2.0 * acceleration_regularization
    H[np.arange(nv, nv + nf), np.arange(nv, nv + nf)] += 2.0 * force_regularization
    if ns:
        H[np.arange(nv + nf, n), np.arange(nv + nf, n)] += 2.0 * float(joint_limit_slack_weight)

    # Contact force Jacobian over all active points (3 nf_points, nv).
    jc = np.zeros((nf, nv))
    slices: list[slice] = []
    offset = 0
    for c in contact_list:
        sl = slice(nv + offset, nv + offset + c.n_forces)
        jc[offset : offset + c.n_forces] = c.force_jacobian(state)
        slices.append(sl)
        offset += c.n_forces

    M, h = state.mass_matrix, state.nonlinear
    dyn = np.hstack([M, -jc.T, np.zeros((nv, ns))])  # M q̈ - J_cᵀ f = S ᵀτ - h

    eq_rows = [dyn[:N_BASE]]
    eq_rhs = [-h[:N_BASE]]
    for c in contact_list:
        jac, rhs = c.motion_constraint(state)
        row = np.zeros((jac.shape[0], n))
        row[:, :nv] = jac
        eq_rows.append(row)
        eq_rhs.append(rhs)
    A = np.vstack(eq_rows)
    b = np.concatenate(eq_rhs)

    torque_matrix = dyn[N_BASE:]
    torque_offset = h[N_BASE:].copy()
    in_rows = [torque_matrix]
    lower = [-limits - torque_offset]
    upper = [limits - torque_offset]
    for c, sl in zip(contact_list, slices):
        fc = c.friction_constraints()
        row = np.zeros((fc.matrix.shape[0], n))
        row[:, sl] = fc.matrix
        in_rows.append(row)
        lower.append(fc.lower)
        upper.append(fc.upper)
    if joint_limits is not None:
        lo, hi = (np.asarray(x, dtype=float) for x in joint_limits)
        if lo.shape != (na,) or hi.shape != (na,):
            raise ConfigError(f"joint_limits must be two arrays of shape ({na},)")
        hz = float(limit_horizon)
        qa, va = state.q[state.model.nq - na :], state.v[N_BASE:]
        acc_lo = 2.0 * (lo - qa - va * hz) / hz**2
        acc_hi = 2.0 * (hi - qa - va * hz) / hz**2
        # Outside a limit already (or moving fast towards it) the two bounds can cross; then
        # only ask for "back towards the inside" so the QP stays feasible.
        crossed = acc_lo > acc_hi
        mid = 0.5 * (acc_lo + acc_hi)
        acc_lo = np.where(crossed, np.minimum(mid, 0.0), acc_lo)
        acc_hi = np.where(crossed, np.maximum(mid, 0.0), acc_hi)
        row = np.zeros((na, n))
        row[:, N_BASE:nv] = np.eye(na)
        if ns:
            row[:, nv + nf :] = np.eye(na)
        in_rows.append(row)
        lower.append(acc_lo)
        upper.append(acc_hi)
    C = np.vstack(in_rows)

    return QpProblem(
        H=H,
        g=g,
        A=A,
        b=b,
        C=C,
        l=np.concatenate(lower),
        u=np.concatenate(upper),
        nv=nv,
        contact_names=tuple(c.name for c in contact_list),
        force_slices=tuple(slices),
        torque_matrix=torque_matrix,
        torque_offset=torque_offset,
        terms=terms,
    )


@dataclass(frozen=True, eq=False)
class QpSolution:
    """Outcome of one QP solve.

    Attributes:
        ok: the solver reported success and the solution is finite.
        status: ProxSuite status name (e.g. ``"PROXQP_SOLVED"``).
        x: primal solution (may be garbage when not ``ok``).
        iterations: solver iterations.
        reinitialized: the QP was (re-)``init``ed this call (new dimensions, first call, or
            after a failure) instead of ``update``d (and, with ``warm_start``, warm-started).
    """

    ok: bool
    status: str
    x: np.ndarray
    iterations: int
    reinitialized: bool


class QpSolver:
    """One ``proxsuite.proxqp.dense.QP`` reused across ticks.

    The object is rebuilt only when ``(n, n_eq, n_in)`` change (a contact switch); otherwise the
    matrices are passed with ``update``. Each solve starts from ProxSuite's default point unless
    ``warm_start``, which seeds it with the previous primal/dual solution.

    Why not warm-started by default: ProxSuite's vectorised builds solve the same data to
    solutions that differ by ~1e-13 between processes (in about half the ticks of a run; the
    cause and the portable build that removes it: :mod:`ljump.control.proxqp_backend`). From a
    cold start that mostly stayed in the last bits, which the controller's torque rounding
    absorbed. From a warm start the difference was carried into the next tick's start, and
    sooner or later (0.15-2 s into a run) one tick's solve stopped an iteration earlier than
    in the other process: two runs of the same command parted ways (one completed the issue-8
    jump while the other fell). With the portable build a warm start would repeat too; it
    was not retried, since it changes every run. The cold start costs ~0.03 ms of median
    solve time: 0.17 against 0.14 ms (1.24x; means 0.44 against 0.32 ms), 13 against 7
    iterations on average, in three alternating 1-s runs of each at 6 m/s in one process.

    Args:
        eps_abs: absolute tolerance of the primal/dual residuals.
        max_iter: outer iteration cap; a capped solve is reported as not ``ok``.
        max_iter_in: inner iteration cap per outer iteration. ProxSuite's default (1500) lets
            an infeasible problem run for seconds; a bound keeps a bad tick short.
        warm_start: seed each solve with the previous tick's solution (faster, not
            reproducible between processes; see above).
    """

    def __init__(self, *, eps_abs: float = 1e-6, max_iter: int = 100, max_iter_in: int = 50,
                 warm_start: bool = False) -> None:
        from ljump.control.proxqp_backend import load_proxqp  # heavy import kept local

        self._proxqp = load_proxqp()
        self._eps_abs = eps_abs
        self._max_iter = max_iter
        self._max_iter_in = max_iter_in
        self.warm_start = warm_start
        self._qp: object | None = None
        self._dims: tuple[int, int, int] | None = None
        self._needs_init = True
        self.solves = 0
        self.failures = 0

    def _new_qp(self, dims: tuple[int, int, int]) -> object:
        qp = self._proxqp.dense.QP(*dims)
        qp.settings.eps_abs = self._eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self._max_iter
        qp.settings.max_iter_in = self._max_iter_in
        # ProxSuite's default (1e-4) declares feasible whole-body QPs infeasible: of 33 failed
        # running ticks that HiGHS found feasible, 6 were still "infeasible" when solved cold;
        # at 1e-6, 1 (and 41 of 47 truly infeasible ones are still detected at once).
        qp.settings.eps_primal_inf = 1e-6
        qp.settings.verbose = False
        guess = self._proxqp.InitialGuess
        qp.settings.initial_guess = guess.WARM_START_WITH_PREVIOUS_RESULT if self.warm_start else guess.NO_INITIAL_GUESS
        return qp

    def solve(self, problem: QpProblem, *, cold: bool = False) -> QpSolution:
        """Solve ``problem``; never raises on solver failure (returns ``ok=False``).

        ``cold``: re-``init`` without the previous solution (e.g. it is many ticks old).
        """
        dims = problem.dims
        # A dense ProxQP object has fixed dimensions: a contact switch needs a new one. With the
        # same dimensions the object is kept; after a failure it is re-``init``ed (cold) since
        # a failed iterate is a bad warm start.
        new_object = self._qp is None or dims != self._dims
        reinit = new_object or self._needs_init or cold
        # ProxSuite wants finite bounds; a large number acts as infinity.
        big = 1e20
        args = (problem.H, problem.g, problem.A, problem.b, problem.C,
                np.clip(problem.l, -big, big), np.clip(problem.u, -big, big))
        self.solves += 1
        try:
            if new_object:
                self._qp = self._new_qp(dims)
                self._dims = dims
            if reinit:
                if not new_object:
                    self._qp.cleanup()  # type: ignore[attr-defined]  # drop the failed iterate
                self._qp.init(*args)  # type: ignore[attr-defined]
            else:
                self._qp.update(*args)  # type: ignore[attr-defined]
            self._qp.solve()  # type: ignore[attr-defined]
            res = self._qp.results  # type: ignore[attr-defined]
            status = res.info.status
            x = np.array(res.x)
            iterations = int(res.info.iter)
        except (RuntimeError, ValueError) as exc:  # ProxSuite raises these on malformed data
            _LOG.warning("QP solver raised: %s", exc)
            self._needs_init = True
            self.failures += 1
            return QpSolution(False, f"exception: {exc}", np.full(problem.n, np.nan), 0, reinit)
        name = getattr(status, "name", str(status))
        ok = status == self._proxqp.QPSolverOutput.PROXQP_SOLVED and bool(np.all(np.isfinite(x)))
        self._needs_init = not ok
        if not ok:
            self.failures += 1
        return QpSolution(ok, name, x, iterations, reinit)
