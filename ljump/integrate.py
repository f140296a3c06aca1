"""Adaptive high-accuracy re-simulation of a template stance phase.

Used to check every NLP optimum (its trajectory and constraint peaks) and by the paper's
simulate-and-optimize baseline. The default is the implicit Radau fed with CasADi's exact
Jacobian. The stance is not stiff at these tolerances: on the 6 m/s thrust and landing the
largest Jacobian eigenvalue is ~700 1/s (near liftoff; ~15 1/s at touchdown), and the explicit
DOP853 (``method="DOP853"``, what the gait check and the paper-method baseline use) reaches the
same liftoff state (within 3e-11 of an rtol-1e-13 run, as Radau) in a fifth to a tenth of the
time (``examples/10_stance_integrators.py``, :func:`stance_jacobian`). Radau stays the default
of the jump's re-simulations because its short steps (~0.14 ms against DOP853's ~1 ms) are the
samples the jump plan interpolates linearly and the humanoid tracks; changing them changes
every humanoid run (docs/performance.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from ljump.errors import SimulationError

# Spring force [N] that marks "the spring has started to compress". f_s = 0 at touchdown by
# construction, so the liftoff root f_s = 0 is only armed once f_s exceeded this value.
COMPRESSION_GUARD = 1e-6


@dataclass(frozen=True)
class StanceSimulation:
    """Result of :func:`simulate_stance`.

    t: solver step times [s] from touchdown (t[0] = 0); x: states (n_t x nx);
    t_liftoff [s] / x_liftoff: liftoff time and state (None if no liftoff before t_max or
    liftoff detection was off); outputs: every stance output evaluated on t (scalars as
    (n_t,), vectors as (n_t x k)); n_steps: accepted solver steps; n_rhs: right-hand side
    evaluations; interpolant: dense state x(t) for any t in [0, t[-1]] (None if dense=False).
    """

    t: np.ndarray
    x: np.ndarray
    t_liftoff: Optional[float]
    x_liftoff: Optional[np.ndarray]
    outputs: dict[str, np.ndarray]
    n_steps: int
    n_rhs: int
    interpolant: Optional[Callable[[np.ndarray], np.ndarray]] = field(default=None, repr=False)
    stance: Optional[ca.Function] = field(default=None, repr=False)
    p: Optional[np.ndarray] = field(default=None, repr=False)

    @property
    def lifted_off(self) -> bool:
        """True if the spring returned to rest length (f_s = 0) before t_max."""
        return self.t_liftoff is not None

    def state_at(self, t: np.ndarray | float) -> np.ndarray:
        """Dense state at time(s) t [s]: (nx,) for a scalar t, (n x nx) for an array."""
        if self.interpolant is None:
            raise SimulationError("simulation was run with dense=False; no interpolant")
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        xs = self.interpolant(ts)
        return xs[0] if np.ndim(t) == 0 else xs

    def outputs_at(self, t: np.ndarray | float) -> dict[str, np.ndarray]:
        """All stance outputs at time(s) t [s] from the dense state."""
        if self.stance is None or self.p is None:
            raise SimulationError("simulation has no stance Function attached")
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        return evaluate_outputs(self.stance, self.state_at(ts), self.p)


def evaluate_outputs(stance: ca.Function, x: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    """Evaluate all outputs of ``stance`` on states x (n x nx) with fixed parameters p."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    n = x.shape[0]
    mapped = stance.map(n)
    res = mapped(x.T, np.tile(np.asarray(p, dtype=float).reshape(-1, 1), (1, n)))
    outs: dict[str, np.ndarray] = {}
    for i, name in enumerate(stance.name_out()):
        arr = np.array(res[i] if isinstance(res, (list, tuple)) else res, dtype=float).T
        outs[name] = arr[:, 0] if arr.shape[1] == 1 else arr
    return outs


def _symbolic_parts(stance: ca.Function, p: np.ndarray) -> tuple[ca.Function, ca.Function,
                                                                   ca.Function]:
    """(xdot(x), d xdot/dx (x), f_s(x)) Functions with the parameters frozen to p."""
    nx = stance.size1_in(0)
    sym: Any = ca.SX if stance.is_a("SXFunction") else ca.MX
    x = sym.sym("x", nx)
    out = stance(x=x, p=ca.DM(p))
    xdot = out["xdot"]
    fs = out["spring_force"] if "spring_force" in stance.name_out() else ca.DM(1.0)
    rhs = ca.Function("rhs_xdot", [x], [xdot])
    jac = ca.Function("rhs_jacobian", [x], [ca.jacobian(xdot, x)])
    fsf = ca.Function("rhs_spring_force", [x], [fs])
    return rhs, jac, fsf


def stance_jacobian(stance: ca.Function, p: Any) -> Callable[[np.ndarray], np.ndarray]:
    """``x -> d xdot/dx`` [1/s] of a stance Function with its parameters frozen to ``p``: its
    eigenvalues say how stiff the stance is at ``x``."""
    return dense_evaluator(_symbolic_parts(stance, np.asarray(p, dtype=float).reshape(-1))[1])


def dense_evaluator(fn: ca.Function) -> Callable[[np.ndarray], np.ndarray]:
    """``x -> dense output 0 of fn(x)`` through a preallocated CasADi function buffer.

    A plain ``fn(x)`` call from Python costs ~25 us of wrapping (numpy -> DM -> numpy) for a
    few hundred SX instructions; scipy's Radau makes ~10^4 such calls per Long Jump stance at
    rtol 1e-10. The buffer evaluates in ~2 us. The returned array is a fresh copy; sparse
    outputs (e.g. the Jacobian) are scattered into a dense array.
    """
    if not hasattr(fn, "buffer"):  # pragma: no cover - CasADi < 3.6
        return lambda x: np.array(fn(x), dtype=float).reshape(fn.size_out(0), order="F")
    shape = fn.size_out(0)
    x_buf = np.zeros(fn.nnz_in(0))
    out_buf = np.zeros(fn.nnz_out(0))
    buf, evaluate = fn.buffer()
    buf.set_arg(0, memoryview(x_buf))
    buf.set_res(0, memoryview(out_buf))
    rows, cols = fn.sparsity_out(0).get_triplet()
    rows_a, cols_a = np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)
    dense = fn.sparsity_out(0).is_dense()

    def call(x: np.ndarray) -> np.ndarray:
        x_buf[:] = x  # buf keeps pointers to these arrays, which live as long as this closure
        evaluate()
        if dense:
            return out_buf.reshape(shape, order="F").copy()
        out = np.zeros(shape)
        out[rows_a, cols_a] = out_buf
        return out

    call._keep = (buf, x_buf, out_buf)  # type: ignore[attr-defined]
    return call


def simulate_stance(stance: ca.Function, x0: Any, p: Any, *, t_max: float = 1.0,
                    rtol: float = 1e-10, atol: float = 1e-12, method: str = "Radau",
                    liftoff: bool = True, dense: bool = True) -> StanceSimulation:
    """Integrate a stance Function from touchdown state x0 with parameters p.

    Uses scipy ``solve_ivp`` (default Radau, order 5, implicit) with the exact CasADi
    Jacobian. With ``liftoff=True`` the run stops at liftoff: ``spring_force`` falling through
    zero after the spring has compressed (the trivial root f_s = 0 at t = 0 is skipped by
    first integrating until f_s > COMPRESSION_GUARD). If f_s turns negative right away
    (the leg extends at touchdown) liftoff is reported at that instant.
    Raises SimulationError if the integrator fails.
    """
    p_num = np.asarray(ca.DM(p) if isinstance(p, ca.DM) else p, dtype=float).reshape(-1)
    y0 = np.asarray(ca.DM(x0) if isinstance(x0, ca.DM) else x0, dtype=float).reshape(-1)
    rhs, jac, fsf = (dense_evaluator(f) for f in _symbolic_parts(stance, p_num))

    def fun(_t: float, y: np.ndarray) -> np.ndarray:
        return rhs(y).reshape(-1)

    def jacobian(_t: float, y: np.ndarray) -> np.ndarray:
        return jac(y)

    def f_s(_t: float, y: np.ndarray) -> float:
        return float(fsf(y)[0, 0])

    def compressed(t: float, y: np.ndarray) -> float:
        return f_s(t, y) - COMPRESSION_GUARD

    def extended(t: float, y: np.ndarray) -> float:
        return f_s(t, y) + COMPRESSION_GUARD

    compressed.terminal, compressed.direction = True, 1.0  # type: ignore[attr-defined]
    extended.terminal, extended.direction = True, -1.0  # type: ignore[attr-defined]
    lift = lambda t, y: f_s(t, y)  # noqa: E731
    lift.terminal, lift.direction = True, -1.0  # type: ignore[attr-defined]

    opts: dict[str, Any] = {"method": method, "rtol": rtol, "atol": atol,
                            "dense_output": dense}
    if method in ("Radau", "BDF", "LSODA"):
        opts["jac"] = jacobian

    def run(t0: float, y: np.ndarray, events: list[Any]) -> Any:
        sol = solve_ivp(fun, (t0, t_max), y, events=events or None, **opts)
        if sol.status < 0:
            raise SimulationError(f"stance integration failed at t = {sol.t[-1]:.6g} s: "
                                  f"{sol.message}")
        return sol

    segments = []
    t_lo: Optional[float] = None
    x_lo: Optional[np.ndarray] = None
    if liftoff:
        first = run(0.0, y0, [compressed, extended])
        segments.append(first)
        if first.status == 1 and len(first.t_events[1]) > 0:
            t_lo, x_lo = float(first.t_events[1][0]), first.y_events[1][0]
        elif first.status == 1:
            second = run(float(first.t[-1]), first.y[:, -1], [lift])
            segments.append(second)
            if second.status == 1:
                t_lo, x_lo = float(second.t_events[0][0]), second.y_events[0][0]
    else:
        segments.append(run(0.0, y0, []))

    ts = [segments[0].t] + [s.t[1:] for s in segments[1:]]
    ys = [segments[0].y.T] + [s.y[:, 1:].T for s in segments[1:]]
    t_all = np.concatenate(ts)
    x_all = np.vstack(ys)
    n_steps = sum(len(s.t) - 1 for s in segments)
    n_rhs = int(sum(s.nfev for s in segments))

    interp: Optional[Callable[[np.ndarray], np.ndarray]] = None
    if dense:
        pieces = [(float(s.t[0]), float(s.t[-1]), s.sol) for s in segments]

        def interp(tq: np.ndarray) -> np.ndarray:
            tq = np.clip(np.asarray(tq, dtype=float), pieces[0][0], pieces[-1][1])
            out = np.empty((tq.size, y0.size))
            for k, (a, b, sol) in enumerate(pieces):
                last = k == len(pieces) - 1
                mask = (tq >= a) & ((tq <= b) if last else (tq < b))
                if np.any(mask):
                    out[mask] = sol(tq[mask]).T
            return out

    outputs = evaluate_outputs(stance, x_all, p_num)
    return StanceSimulation(t=t_all, x=x_all, t_liftoff=t_lo, x_liftoff=x_lo, outputs=outputs,
                            n_steps=n_steps, n_rhs=n_rhs, interpolant=interp, stance=stance,
                            p=p_num)


def _component(values: np.ndarray, component: Optional[int]) -> np.ndarray:
    if values.ndim == 1:
        return values
    return values[:, 2 if component is None else component]


def peak_output(sim: StanceSimulation, name: str, component: Optional[int] = None,
                resolution: float = 1e-4, minimum: bool = False) -> tuple[float, float]:
    """(time [s], value) of the true maximum (or minimum) of a stance output.

    Vector outputs need ``component`` (default 2, the z component, e.g. vertical GRF).
    A uniform grid of ``resolution`` [s] plus the solver steps locates the peak (the
    passive GRF peak is only ~5 ms wide), then a bounded scalar search on the dense solution
    refines it to ~1e-9 s.
    """
    if sim.interpolant is None:
        vals = _component(sim.outputs[name], component)
        i = int(np.argmin(vals) if minimum else np.argmax(vals))
        return float(sim.t[i]), float(vals[i])
    t_end = float(sim.t[-1])
    grid = np.union1d(np.linspace(0.0, t_end, max(int(t_end / resolution), 2) + 1), sim.t)
    sign = -1.0 if minimum else 1.0
    vals = sign * _component(sim.outputs_at(grid)[name], component)
    i = int(np.argmax(vals))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]

    def neg(tq: float) -> float:
        return -sign * float(_component(sim.outputs_at(np.array([tq]))[name], component)[0])

    best_t, best_v = float(grid[i]), float(vals[i])
    if hi > lo:
        res = minimize_scalar(neg, bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-9})
        if -res.fun > best_v:
            best_t, best_v = float(res.x), float(-res.fun)
    return best_t, sign * best_v
