"""Direct (orthogonal) collocation with a free phase duration.

Per interval k the state is the Lagrange polynomial through the node state x_k (tau = 0) and d
collocation states x_k1..x_kd (Radau or Legendre roots in (0, 1]). One SX function per interval
returns the collocation defects ``sum_r C[r, j] x_kr - h_k f(x_kj)`` (scaled by the state scale)
and the end state ``sum_r D[r] x_kr``; it is mapped over all intervals. Continuity
``end_k - x_{k+1} = 0`` links the intervals. Radau (stiffly accurate, L-stable) is the default:
the right choice for the stiff early stance.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ljump.errors import ConfigError
from ljump.transcription.mesh import Mesh
from ljump.transcription.multiple_shooting import IntervalHook, check_intervals
from ljump.transcription.phase import DiscretePhase, FloatArray, Phase, call_dynamics, sx_dynamics

if TYPE_CHECKING:
    from ljump.transcription.problem import NlpProblem, NlpSolution

SCHEMES = ("radau", "legendre")
DEFAULT_INTERVALS = 30


def collocation_coefficients(
    degree: int, scheme: str
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Points tau (d+1, starting with 0), derivative matrix C ((d+1) x (d+1), C[r, j] =
    dL_r/dtau at tau_j) and end-point weights D (d+1, D[r] = L_r(1))."""
    tau = np.concatenate([[0.0], np.asarray(ca.collocation_points(degree, scheme), dtype=float)])
    n = tau.size
    c = np.zeros((n, n))
    d = np.zeros(n)
    for r in range(n):
        basis = np.poly1d([1.0])
        for s in range(n):
            if s != r:
                basis *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        d[r] = basis(1.0)
        deriv = np.polyder(basis)
        c[r, :] = deriv(tau)
    return tau, c, d


def lagrange_weights(tau: FloatArray, at: FloatArray) -> FloatArray:
    """Matrix W (len(at) x len(tau)) with W[i, r] = L_r(at_i), for interpolating samples."""
    at = np.asarray(at, dtype=float)
    w = np.ones((at.size, tau.size))
    for r in range(tau.size):
        for s in range(tau.size):
            if s != r:
                w[:, r] *= (at - tau[s]) / (tau[r] - tau[s])
    return w


class Collocation:
    """Collocation: ``Collocation(intervals=30, degree=3, scheme='radau', mesh=None)``.

    Args:
        intervals: number of intervals N (default 30; implied by ``mesh`` if given).
        degree: collocation points per interval d (>= 1; order 2d-1 Radau, 2d Legendre).
        scheme: 'radau' (includes tau = 1, stiffly accurate) or 'legendre' (Gauss).
        mesh: a :class:`Mesh` or interval fractions; None = uniform.
        parallelization: CasADi map mode ('serial' default).
        interval_hook: optional replacement of the per-interval function (code generation).
    """

    def __init__(
        self,
        intervals: int | None = None,
        degree: int = 3,
        scheme: str = "radau",
        mesh: Mesh | Sequence[float] | None = None,
        *,
        parallelization: str = "serial",
        interval_hook: IntervalHook | None = None,
    ) -> None:
        if scheme not in SCHEMES:
            raise ConfigError(f"collocation scheme '{scheme}' not allowed; use one of {SCHEMES}")
        if degree < 1:
            raise ConfigError(f"collocation degree must be >= 1, got {degree}")
        self.mesh = check_intervals(intervals, mesh, DEFAULT_INTERVALS)
        self.degree = int(degree)
        self.scheme = scheme
        self.parallelization = parallelization
        self.interval_hook = interval_hook
        self.tau, self.c, self.d = collocation_coefficients(self.degree, scheme)

    def __repr__(self) -> str:
        return (f"Collocation(intervals={self.mesh.intervals}, degree={self.degree}, "
                f"scheme='{self.scheme}')")

    @property
    def label(self) -> str:
        """Short description for result files, e.g. 'collocation(radau3, N=30)'."""
        return f"collocation({self.scheme}{self.degree}, N={self.mesh.intervals})"

    def interval_function(self, phase: Phase) -> ca.Function:
        """``G(x0, xc, p, h) -> (defects nx x d, x_end nx)`` in SX; defects scaled by the state
        scale, so a unit defect is one 'typical magnitude' of error."""
        dyn = sx_dynamics(phase.dynamics)
        sym = ca.SX if dyn.is_a("SXFunction") else ca.MX
        nx, d = phase.nx, self.degree
        inv_scale = ca.DM(1.0 / phase.scale_vector())
        x0 = sym.sym("x0", nx)
        xc = sym.sym("xc", nx, d)
        p = sym.sym("p", phase.np_)
        h = sym.sym("h")
        pts = [x0] + [xc[:, j] for j in range(d)]
        defects = []
        for j in range(1, d + 1):
            slope = sum(self.c[r, j] * pts[r] for r in range(d + 1))
            xdot = call_dynamics(dyn, pts[j], p)[0]
            defects.append((slope - h * xdot) * inv_scale)
        x_end = sum(self.d[r] * pts[r] for r in range(d + 1))
        return ca.Function(
            f"{phase.dynamics.name()}_{self.scheme}{d}",
            [x0, xc, p, h], [ca.horzcat(*defects), x_end],
            ["x0", "xc", "p", "h"], ["defects", "x_end"],
        )

    def discretize(self, problem: NlpProblem, phase: Phase) -> DiscretePhase:
        """Add node and collocation states, collocation and continuity constraints."""
        phase.validate()
        nx, n_int, d = phase.nx, self.mesh.intervals, self.degree
        scale = phase.scale_vector()
        fractions = self.mesh.array
        breaks = self.mesh.breakpoints
        fn = self.interval_function(phase)
        interval_fn = self.interval_hook(fn) if self.interval_hook else fn

        x_name, c_name = f"{phase.name}.x", f"{phase.name}.xc"
        nodes = problem.variable(x_name, (nx, n_int + 1), scale=scale)
        colloc = problem.variable(c_name, (nx, n_int * d), scale=scale)
        params = ca.repmat(ca.MX(phase.params), 1, n_int)
        lengths = phase.duration * ca.DM(fractions).T
        defects, ends = problem.map_block(
            interval_fn, n_int, [nodes[:, :-1], colloc, params, lengths], self.parallelization
        )
        problem.constraint(
            f"{phase.name}.initial", nodes[:, 0] - ca.MX(phase.x0), lower=0.0, upper=0.0,
            scale=scale, kind="defect",
        )
        problem.constraint(
            f"{phase.name}.collocation", defects, lower=0.0, upper=0.0, kind="defect"
        )
        problem.constraint(
            f"{phase.name}.continuity", ends - nodes[:, 1:], lower=0.0, upper=0.0,
            scale=scale, kind="defect",
        )

        # Points for outputs/path constraints, in time order: node k, then the collocation
        # points of interval k strictly inside it (Radau's tau = 1 point equals node k+1).
        taus: list[float] = []
        kinds: list[str] = []
        columns: list[ca.MX] = []
        interior = [j for j in range(d) if self.tau[j + 1] < 1.0 - 1e-12]
        for k in range(n_int):
            taus.append(breaks[k])
            kinds.append("node")
            columns.append(nodes[:, k])
            for j in interior:
                taus.append(breaks[k] + fractions[k] * self.tau[j + 1])
                kinds.append("collocation")
                columns.append(colloc[:, k * d + j])
        taus.append(1.0)
        kinds.append("node")
        columns.append(nodes[:, n_int])
        point_states = ca.horzcat(*columns)

        tau = self.tau

        def sampler(solution: NlpSolution, samples: int) -> tuple[FloatArray, FloatArray]:
            xn = solution.value(nodes)
            xcv = solution.value(colloc)
            duration = float(solution.value(phase.duration).reshape(-1)[0])
            weights = lagrange_weights(tau, np.arange(samples) / samples)
            ts: list[FloatArray] = []
            xs: list[FloatArray] = []
            for k in range(n_int):
                pts = np.column_stack([xn[:, k], xcv[:, k * d:(k + 1) * d]])  # nx x (d+1)
                xs.append(weights @ pts.T)
                ts.append(duration * (breaks[k] + fractions[k] * np.arange(samples) / samples))
            ts.append(np.array([duration]))
            xs.append(xn[:, -1].reshape(1, -1))
            return np.concatenate(ts), np.vstack(xs)

        colloc_taus = np.array(
            [breaks[k] + fractions[k] * tau[j + 1] for k in range(n_int) for j in range(d)]
        )

        def guess_setter(prob: NlpProblem, guess: Callable[[FloatArray], FloatArray]) -> None:
            prob.set_guess(x_name, guess(breaks))
            prob.set_guess(c_name, guess(colloc_taus))

        discrete = DiscretePhase(
            phase=phase,
            fractions=fractions,
            node_states=nodes,
            point_taus=np.asarray(taus),
            point_states=point_states,
            point_kinds=np.array(kinds),
            sampler=sampler,
            interval_function=interval_fn,
            state_variables=(x_name, c_name),
            guess_setter=guess_setter,
            problem=problem,
        )
        discrete.set_state_guess(problem)
        return discrete
