"""Periodic two-step 3D-SLIP running gait at a given forward speed (DESIGN sections 4-5).

One step, for the stance leg whose hip is at p_hip = [0, -+w, 0]:
top of flight (TOF, vz = 0) -> ballistic fall -> touchdown with the foot of eq. (12) ->
3D-SLIP stance -> liftoff (spring at rest length) -> ballistic rise -> next TOF.
The gait is *mirror periodic*: the next TOF has the same height and forward speed, and the
lateral velocity and the lateral position about the gait's mid-line (y = 0) flip sign, so the
following step of the other leg is the mirror image and two steps are periodic.

Unknowns: TOF lateral velocity vy and lateral position y, touchdown angles theta and phi, and
the stance time. Conditions: next TOF height = TOF height, next vy = -vy, next y = -y, the
stance foot at y = -+step_width/2, spring at rest length at liftoff. Equal forward speed then
follows from energy conservation (imposing it too would make the equations redundant) and is
*checked* by the re-simulation. The free choices are in :class:`GaitSettings`.

Solution in three stages:

1. initial guess from a forward simulation (a scan over theta of the sagittal return height,
   or the neighbouring gait given as ``warm_start``);
2. IPOPT on a multiple-shooting RK4 transcription of the stance with free stance time;
3. Newton polish on the *adaptive* (DOP853, rtol 1e-12) step map, using the exact Jacobian of
   the discretized map (a quasi-Newton step: the two maps differ by ~1e-8, so each iteration
   gains about eight digits). The reported gait is the re-simulated one; its periodicity error
   is measured, never assumed.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, fields, replace
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from ljump.errors import ConfigError, InfeasibleError, SolverError
from ljump.gait.settings import STANCE_LEGS, GaitSettings
from ljump.gait.step_map import (
    step_expressions,
    apex_return_map,
    liftoff_to_tof,
    stance_interval,
    touchdown,
)
from ljump.gait.verify import StepSimulation, simulate_step
from ljump.templates.params import ModelParams
from ljump.threads import one_thread

Vec3 = tuple[float, float, float]

#: Allowed forward speeds [m/s] (input validation); SUPPORTED_SPEEDS is what the default
#: settings are tested for.
MAX_SPEED: float = 12.0
SUPPORTED_SPEEDS: tuple[float, float] = (3.0, 8.0)

# Bounds of the unknowns (Table III for theta, phi); stance time search range [s].
THETA_BOUNDS = (0.0, math.pi / 4)
PHI_BOUNDS = (-math.pi / 4, math.pi / 4)
STANCE_TIME_BOUNDS = (0.02, 0.6)
# Smallest TOF-to-touchdown drop [m] the NLP may use (keeps sqrt(2 g drop) differentiable).
MIN_DROP = 1e-5
# IPOPT endings that mean "no periodic orbit here" rather than a numerical failure.
_INFEASIBLE_STATUSES: frozenset[str] = frozenset({
    "Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility",
    "Search_Direction_Becomes_Too_Small"})

# The JSON keys of DESIGN section 8 (`gait` object), in contract order.
CONTRACT_KEYS: tuple[str, ...] = (
    "tof_position", "tof_velocity", "theta", "phi", "l_td", "k_s", "p_hip",
    "touchdown_height", "touchdown_span", "stance_time", "flight_time")


@dataclass(frozen=True)
class Gait:
    """A verified mirror-periodic 3D-SLIP running step. SI units, angles [rad], world frame.

    The step starts at the TOF ``tof_position`` (x = 0, y about the gait mid-line) with
    ``tof_velocity`` (vz = 0) and uses the stance leg ``leg`` whose hip is at ``p_hip`` (CoM to
    hip, [m]). ``theta``, ``phi``, ``l_td`` place the foot by eq. (12) at ``foot_position``
    (z = 0); ``k_s`` [N/m] is the leg stiffness and ``rest_length`` [m] the CoM-to-foot
    distance at touchdown (the spring's rest length). ``touchdown_height`` [m] is the CoM height
    at touchdown, ``touchdown_span`` [m] the forward (x) distance from the CoM to the foot at
    touchdown (positive: foot ahead). ``stance_time`` [s]; ``flight_time`` [s] = TOF -> TD
    plus LO -> next TOF (the whole flight of one step). ``peak_vertical_grf`` [N],
    ``min_com_height`` [m] over the stance. ``liftoff_*`` is the CoM at liftoff,
    ``next_tof_*`` the following TOF (the mirror of this one, shifted by ``step_length`` [m]
    in x). ``periodicity_error`` is max |next TOF - mirrored TOF| over (y, z, vx, vy, vz) of
    the adaptive re-simulation [m, m/s]. ``iterations`` / ``solve_time`` [s] describe the
    IPOPT solve, ``polish_iterations`` the Newton steps on the adaptive map.
    """

    speed: float
    leg: str
    tof_position: Vec3
    tof_velocity: Vec3
    theta: float
    phi: float
    l_td: float
    k_s: float
    p_hip: Vec3
    touchdown_height: float
    touchdown_span: float
    touchdown_position: Vec3
    touchdown_velocity: Vec3
    foot_position: Vec3
    rest_length: float
    stance_time: float
    flight_time: float
    peak_vertical_grf: float
    min_com_height: float
    liftoff_position: Vec3
    liftoff_velocity: Vec3
    next_tof_position: Vec3
    next_tof_velocity: Vec3
    step_length: float
    step_width: float
    periodicity_error: float
    iterations: int
    solve_time: float
    polish_iterations: int

    @property
    def controls(self) -> np.ndarray:
        """Step controls u = [theta, phi, l_td, k_s] of the apex return map."""
        return np.array([self.theta, self.phi, self.l_td, self.k_s])

    @property
    def tof_state(self) -> np.ndarray:
        """Return-map state [z, vx, vy] at this TOF."""
        return np.array([self.tof_position[2], self.tof_velocity[0], self.tof_velocity[1]])

    def return_map(self, settings: GaitSettings | None = None,
                   params: ModelParams | None = None) -> ca.Function:
        """:func:`apex_return_map` of this gait's stance leg (discretization of ``settings``),
        its liftoff root-finder started at this gait's stance time."""
        s = settings or GaitSettings()
        return apex_return_map(params or ModelParams(), self.p_hip, intervals=s.intervals,
                               substeps=s.substeps, stance_time_guess=self.stance_time)

    def mirrored(self) -> Gait:
        """The same gait seen from the other leg's step (y, vy, phi and p_hip negated)."""
        def flip(v: Vec3) -> Vec3:
            return (v[0], -v[1], v[2])

        changes: dict[str, Any] = {name: flip(getattr(self, name)) for name in (
            "tof_position", "tof_velocity", "p_hip", "touchdown_position", "touchdown_velocity",
            "foot_position", "liftoff_position", "liftoff_velocity", "next_tof_position",
            "next_tof_velocity")}
        changes["phi"] = -self.phi
        changes["leg"] = "left" if self.leg == "right" else "right"
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: the DESIGN section 8 ``gait`` keys first, then every other field."""
        data = {k: _jsonable(v) for k, v in asdict(self).items()}
        ordered = {k: data.pop(k) for k in CONTRACT_KEYS}
        ordered.update(data)
        return ordered

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Gait:
        """Inverse of :meth:`to_dict` (extra keys are ignored; missing keys raise)."""
        kwargs: dict[str, Any] = {}
        for f in fields(cls):
            if f.name not in data:
                raise ConfigError(f"gait.{f.name} missing from the saved gait")
            value = data[f.name]
            kwargs[f.name] = tuple(float(x) for x in value) if isinstance(value, list) else value
        return cls(**kwargs)


def _jsonable(value: Any) -> Any:
    if isinstance(value, tuple):
        return [float(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def _vec(a: Any) -> Vec3:
    arr = np.asarray(a, dtype=float).reshape(-1)
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def validate_speed(speed: Any) -> float:
    """The forward speed [m/s] as a float, or ConfigError naming the key and allowed range."""
    try:
        value = float(speed)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and 0.0 < value <= MAX_SPEED):
        lo, hi = SUPPORTED_SPEEDS
        shown = speed.strip() if isinstance(speed, str) else repr(speed)
        raise ConfigError(
            f"speed = {shown}: allowed 0 < speed <= {MAX_SPEED:g} m/s (the default gait "
            f"settings are tested for {lo:g}-{hi:g} m/s)")
    return value


# ----------------------------------------------------------------------------------------
# Symbolic pieces, built once per (params, leg geometry, discretization)
# ----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Symbolic:
    """Cached CasADi objects of one gait problem structure."""

    nlp: ca.Function            # IPOPT solver; parameters [z0, vx, l_td, k_s, foot_y]
    lbg: np.ndarray
    ubg: np.ndarray
    n_nodes: int
    forward: ca.Function        # fixed-step RK4 trajectory for guesses
    forward_dt: float
    residual_jac: ca.Function   # (q, par, t_guess) -> (residual, d residual / d q)
    tof_map: ca.Function        # TOF (y, z, vx, vy) + q controls -> TD state, r0, foot
    g: float                    # gravity magnitude [m/s^2]
    hip_height: float           # p_hip z [m] (hip above the CoM)


def _periodicity_residual(expr: dict[str, Any], vy0: Any, y0: Any, z0: Any,
                          foot_y: Any) -> Any:
    """[z', vy' + vy, y' + y, foot y - target] for a step from TOF (0, y0, z0)."""
    tof_next = expr["tof_next"]
    return ca.vertcat(tof_next[0] - z0, tof_next[2] + vy0, 2 * y0 + expr["lateral_shift"],
                      y0 + expr["foot_offset"][1] - foot_y)


def _build_nlp(params: ModelParams, p_hip: Vec3, interval: ca.Function, n: int
               ) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """Multiple-shooting NLP of one mirror-periodic step: (IPOPT solver, lbg, ubg).

    w = [vy0, y0, theta, phi, T, X_1 .. X_N] (X_k the stance state at node k, X_0 the
    touchdown state as an expression); parameters par = [z0, vx, l_td, k_s, foot_y].
    The objective is zero: after the conditions the system is square, so IPOPT acts as a
    bounded Newton solver (bounds keep it on the running branch theta <= 45 deg).
    """
    q = ca.MX.sym("q", 4)
    t_st = ca.MX.sym("T")
    nodes = ca.MX.sym("X", 6, n)
    par = ca.MX.sym("par", 5)
    z0, vx, l_td, k_s, foot_y = (par[i] for i in range(5))
    vy0, y0, theta, phi = (q[i] for i in range(4))
    u = ca.vertcat(theta, phi, l_td, k_s)
    td = touchdown(ca.vertcat(0, y0, z0), ca.vertcat(vx, vy0, 0), u, ca.DM(p_hip), params)
    p_st = ca.vertcat(k_s, td["r0"])
    starts = ca.horzcat(td["x0"], nodes[:, : n - 1])
    ends = interval.map(n)(starts, ca.repmat(p_st, 1, n), ca.repmat(t_st / n, 1, n))
    x_lo = nodes[:, n - 1]
    nxt = liftoff_to_tof(x_lo[0:3] + td["p_f"], x_lo[3:6], params)
    radius = ca.sqrt(ca.sum1(nodes[0:3, :] ** 2)).T
    g = [
        ca.vec(ends - nodes),                          # continuity (6 n)
        radius[n - 1] - td["r0"],                      # liftoff: spring at rest length
        nxt["p_tof"][2] - z0,                          # same TOF height
        nxt["v_tof"][1] + vy0,                         # lateral velocity mirrored
        nxt["p_tof"][1] + y0,                          # lateral position mirrored
        td["p_f"][1] - foot_y,                         # footprint on its track
        radius[0 : n - 1] - td["r0"],                  # spring compressed before liftoff
        x_lo[5],                                       # rising at liftoff
        z0 - td["touchdown_height"],                   # foot reaches the ground from TOF
    ]
    n_eq = 6 * n + 5
    lbg = np.concatenate([np.zeros(n_eq), np.full(n - 1, -np.inf), [0.0, MIN_DROP]])
    ubg = np.concatenate([np.zeros(n_eq), np.zeros(n - 1), [np.inf, np.inf]])
    w = ca.vertcat(q, t_st, ca.vec(nodes))
    nlp = {"x": w, "p": par, "f": ca.MX(0), "g": ca.vertcat(*g)}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-12, "ipopt.max_iter": 200,
            "error_on_fail": False,
            # NaNs of sqrt(2 g drop) at rejected trial points are expected; IPOPT backtracks.
            "show_eval_warnings": False}
    return ca.nlpsol("gait_nlp", "ipopt", nlp, opts), lbg, ubg


def _build_residual(params: ModelParams, p_hip: Vec3, n: int, substeps: int) -> ca.Function:
    """(q, par, t_guess) -> (residual, d residual/dq, liftoff time) of the discretized step.

    Single shooting with the liftoff time from a Newton root-finder (exact derivatives by
    the implicit-function theorem); the Jacobian drives the polish on the adaptive map.
    """
    q_s = ca.SX.sym("q", 4)
    par_s = ca.SX.sym("par", 5)
    t_s = ca.SX.sym("T")
    tof_s = ca.vertcat(par_s[0], par_s[1], q_s[0])
    u_s = ca.vertcat(q_s[2], q_s[3], par_s[2], par_s[3])
    expr = step_expressions(tof_s, u_s, t_s, p_hip, params, n, substeps)
    lo_res = ca.Function("lo_res", [t_s, ca.vertcat(q_s, par_s)], [expr["liftoff_residual"]])
    root = ca.rootfinder("gait_liftoff_time", "newton", lo_res,
                         {"abstol": 1e-14, "max_iter": 50, "error_on_fail": True})
    res_s = _periodicity_residual(expr, q_s[0], q_s[1], par_s[0], par_s[4])
    res_fn = ca.Function("gait_residual_T", [q_s, par_s, t_s], [res_s])
    q_m, par_m, tg_m = ca.MX.sym("q", 4), ca.MX.sym("par", 5), ca.MX.sym("tg")
    t_lo = root(tg_m, ca.vertcat(q_m, par_m))
    r_m = res_fn(q_m, par_m, t_lo)
    return ca.Function("gait_residual", [q_m, par_m, tg_m], [r_m, ca.jacobian(r_m, q_m), t_lo])


@lru_cache(maxsize=8)
def _symbolic(params: ModelParams, p_hip: Vec3, intervals: int, substeps: int) -> _Symbolic:
    """Build (once per structure) the NLP, the guess simulator and the polish residual."""
    interval = stance_interval(params, substeps)
    solver, lbg, ubg = _build_nlp(params, p_hip, interval, intervals)

    # forward simulation for guesses: 1 ms RK4 steps over the longest allowed stance
    dt = 1e-3
    x_s = ca.SX.sym("x", 6)
    p_s = ca.SX.sym("p", 2)
    step = ca.Function("rk4_fixed", [x_s, p_s], [interval(x_s, p_s, dt)])
    forward = step.mapaccum("forward_stance", int(STANCE_TIME_BOUNDS[1] / dt))

    tof_q = ca.SX.sym("tof_q", 8)  # [y0, z0, vx, vy0, theta, phi, l_td, k_s]
    td_s = touchdown(ca.vertcat(0, tof_q[0], tof_q[1]), ca.vertcat(tof_q[2], tof_q[3], 0),
                     tof_q[4:8], ca.DM(p_hip), params)
    tof_map = ca.Function("tof_to_stance", [tof_q], [td_s["x0"], td_s["r0"], td_s["p_f"]])
    return _Symbolic(nlp=solver, lbg=lbg, ubg=ubg, n_nodes=intervals, forward=forward,
                     forward_dt=dt, residual_jac=_build_residual(params, p_hip, intervals,
                                                                 substeps),
                     tof_map=tof_map, g=params.g, hip_height=p_hip[2])


# ----------------------------------------------------------------------------------------
# Initial guess
# ----------------------------------------------------------------------------------------

def _forward(sym: _Symbolic, y0: float, z0: float, vx: float, vy0: float, u: np.ndarray
             ) -> tuple[float, np.ndarray, np.ndarray, float, np.ndarray] | None:
    """Fixed-step forward simulation of one step: (T, trajectory, foot, r0, next TOF [z,vx,vy])

    or None if the foot cannot reach the ground or the leg does not lift off rising.
    """
    if z0 - (u[2] * math.cos(u[0]) - sym.hip_height) <= MIN_DROP:
        return None
    x0, r0, p_f = sym.tof_map(np.concatenate([[y0, z0, vx, vy0], u]))
    x0 = np.asarray(x0, float).reshape(-1)
    r0 = float(r0)
    traj = np.hstack([x0[:, None], np.asarray(sym.forward(x0, [u[3], r0]), float)])
    radius = np.linalg.norm(traj[0:3], axis=0)
    out = np.nonzero(radius[1:] >= r0)[0]
    if out.size == 0:
        return None
    k = int(out[0]) + 1  # first sample back at rest length
    a, b = radius[k - 1] - r0, radius[k] - r0
    frac = -a / (b - a) if b != a else 1.0
    t_lo = (k - 1 + frac) * sym.forward_dt
    x_lo = traj[:, k - 1] + frac * (traj[:, k] - traj[:, k - 1])
    if x_lo[5] <= 0.0 or t_lo < STANCE_TIME_BOUNDS[0]:
        return None
    z_next = x_lo[2] + x_lo[5] ** 2 / (2 * sym.g)
    times = np.arange(traj.shape[1]) * sym.forward_dt
    return t_lo, np.vstack([times, traj]), np.asarray(p_f, float).reshape(-1), r0, \
        np.array([z_next, x_lo[3], x_lo[4]])


def _lateral_guess(theta: float, l_td: float, p_hip: Vec3, foot_y: float) -> float:
    """phi [rad] putting the foot on its track for a CoM on the mid-line (eq. 12)."""
    s = (p_hip[1] - foot_y) / max(l_td * math.sin(theta), 1e-6)
    return float(np.clip(math.asin(float(np.clip(s, -0.7, 0.7))), *PHI_BOUNDS))


def _cold_guess(sym: _Symbolic, speed: float, settings: GaitSettings, p_hip: Vec3,
                foot_y: float) -> np.ndarray:
    """q = [vy0, y0, theta, phi] from a scan of the return height over theta.

    Takes the first theta (smallest, the usual running branch) where the one-step return
    height crosses the TOF height from below. Raises InfeasibleError (the fold) if it never
    does.
    """
    z0 = settings.tof_height
    thetas = np.radians(np.arange(1.0, 45.01, 1.0))
    prev: tuple[float, float] | None = None
    for th in thetas:
        phi = _lateral_guess(th, settings.l_td, p_hip, foot_y)
        u = np.array([th, phi, settings.l_td, settings.k_s])
        fw = _forward(sym, 0.0, z0, speed, 0.0, u)
        if fw is None:
            prev = None
            continue
        d = fw[4][0] - z0
        if prev is not None and prev[1] < 0.0 <= d:
            th_root = prev[0] + (th - prev[0]) * (-prev[1]) / (d - prev[1])
            return np.array([0.0, 0.0, th_root, _lateral_guess(th_root, settings.l_td, p_hip,
                                                                 foot_y)])
        prev = (th, d)
    raise InfeasibleError(_fold_message(speed, settings))


def _fold_message(speed: float, settings: GaitSettings) -> str:
    th_max = math.degrees(THETA_BOUNDS[1])
    return (f"no periodic 3D-SLIP running gait at speed {speed:g} m/s with gait.tof_height = "
            f"{settings.tof_height:g} m, gait.l_td = {settings.l_td:g} m, gait.k_s = "
            f"{settings.k_s / 1e3:g} kN/m (theta <= {th_max:g} deg): periodic gaits fold and "
            f"exist only above a minimum TOF height for a given leg length and stiffness; "
            f"raise gait.tof_height or change gait.l_td / gait.k_s")


def _initial_w(sym: _Symbolic, q: np.ndarray, speed: float, settings: GaitSettings
               ) -> np.ndarray | None:
    """Full NLP initial point from a forward simulation with the guessed q."""
    u = np.array([q[2], q[3], settings.l_td, settings.k_s])
    fw = _forward(sym, q[1], settings.tof_height, speed, q[0], u)
    if fw is None:
        return None
    t_lo, traj = fw[0], fw[1]
    n = sym.n_nodes
    t_nodes = np.linspace(0.0, t_lo, n + 1)[1:]
    nodes = np.vstack([np.interp(t_nodes, traj[0], traj[1 + i]) for i in range(6)])
    return np.concatenate([q, [t_lo], nodes.reshape(-1, order="F")])


# ----------------------------------------------------------------------------------------
# Solve
# ----------------------------------------------------------------------------------------

def _solve_nlp(sym: _Symbolic, w0: np.ndarray, par: np.ndarray, speed: float,
               settings: GaitSettings) -> tuple[np.ndarray, int]:
    lbx = np.full(w0.size, -np.inf)
    ubx = np.full(w0.size, np.inf)
    lbx[0:5] = [-3.0, -1.0, THETA_BOUNDS[0], PHI_BOUNDS[0], STANCE_TIME_BOUNDS[0]]
    ubx[0:5] = [3.0, 1.0, THETA_BOUNDS[1], PHI_BOUNDS[1], STANCE_TIME_BOUNDS[1]]
    lbx[7::6] = 0.0  # CoM height above the ground at every node (z is index 2 of each node)
    with one_thread():  # as every IPOPT solve (ljump/threads.py)
        sol = sym.nlp(x0=w0, p=par, lbx=lbx, ubx=ubx, lbg=sym.lbg, ubg=sym.ubg)
    stats = sym.nlp.stats()
    w = np.asarray(sol["x"], float).reshape(-1)
    g = np.asarray(sol["g"], float).reshape(-1)
    viol = float(np.max(np.maximum(0.0, np.maximum(sym.lbg - g, g - sym.ubg))))
    status = str(stats.get("return_status", "unknown"))
    if stats.get("success", False) and viol <= 1e-8:
        return w, int(stats.get("iter_count", 0))
    if status in _INFEASIBLE_STATUSES:
        raise InfeasibleError(_fold_message(speed, settings) + f" (IPOPT: {status})")
    raise SolverError(f"gait NLP at speed {speed:g} m/s did not converge: IPOPT {status}, "
                      f"constraint violation {viol:.2e}")


def _adaptive_residual(q: np.ndarray, speed: float, settings: GaitSettings, p_hip: Vec3,
                       foot_y: float, params: ModelParams) -> tuple[np.ndarray, StepSimulation]:
    """Periodicity residual of the adaptive step [z, vy, y, foot y] and the step itself."""
    u = np.array([q[2], q[3], settings.l_td, settings.k_s])
    step = simulate_step(np.array([0.0, q[1], settings.tof_height]),
                         np.array([speed, q[0], 0.0]), u, np.asarray(p_hip), params)
    res = np.array([step.next_tof_position[2] - settings.tof_height,
                    step.next_tof_velocity[1] + q[0],
                    step.next_tof_position[1] + q[1],
                    step.foot[1] - foot_y])
    return res, step


def periodicity_error(step: StepSimulation) -> float:
    """max |next TOF - mirrored TOF| over (y, z, vx, vy, vz) of a step [m, m/s]."""
    p0, v0 = step.tof_position, step.tof_velocity
    p1, v1 = step.next_tof_position, step.next_tof_velocity
    diffs = [p1[1] + p0[1], p1[2] - p0[2], v1[0] - v0[0], v1[1] + v0[1], v1[2] - v0[2]]
    return float(np.max(np.abs(diffs)))


def solve_gait(speed: float, settings: GaitSettings, params: ModelParams, *,
               warm_start: Gait | None = None) -> Gait:
    """Solve the mirror-periodic 3D-SLIP running step at forward ``speed`` [m/s].

    ``settings`` holds the free choices (TOF height, l_td, k_s, hip offset, step width, stance
    leg, discretization); ``params`` the model constants (m = m1 + m2, g). ``warm_start``: a
    gait at a neighbouring speed with the same settings (skips the theta scan).
    Raises ConfigError for a bad speed, InfeasibleError when no periodic gait exists (the
    fold: TOF height too low for this leg length and stiffness), SolverError when the NLP or
    the polish does not reach ``settings.periodicity_tol``.
    """
    speed = validate_speed(speed)
    if settings.stance_leg not in STANCE_LEGS:
        raise ConfigError(f"gait.stance_leg = {settings.stance_leg!r}: allowed right, left")
    t_start = time.perf_counter()
    p_hip = settings.p_hip()
    side = -1.0 if settings.stance_leg == "right" else 1.0
    foot_y = side * settings.step_width / 2
    sym = _symbolic(params, p_hip, settings.intervals, settings.substeps)
    par = np.array([settings.tof_height, speed, settings.l_td, settings.k_s, foot_y])

    w = None
    iterations = 0
    if warm_start is not None and warm_start.leg == settings.stance_leg:
        q_ws = np.array([warm_start.tof_velocity[1], warm_start.tof_position[1],
                         warm_start.theta, warm_start.phi])
        w0 = _initial_w(sym, q_ws, speed, settings)
        if w0 is not None:
            try:
                w, iterations = _solve_nlp(sym, w0, par, speed, settings)
            except (InfeasibleError, SolverError):
                w = None  # a far-away warm start can mislead IPOPT: retry from the scan
    if w is None:
        w0 = _initial_w(sym, _cold_guess(sym, speed, settings, p_hip, foot_y), speed,
                        settings)
        if w0 is None:
            raise InfeasibleError(_fold_message(speed, settings))
        w, iterations = _solve_nlp(sym, w0, par, speed, settings)
    q = w[0:4].copy()
    t_guess = float(w[4])

    res, step = _adaptive_residual(q, speed, settings, p_hip, foot_y, params)
    polish_iterations = 0
    if settings.polish:
        for _ in range(6):
            if periodicity_error(step) <= 0.1 * settings.periodicity_tol and \
                    abs(res[3]) <= 0.1 * settings.periodicity_tol:
                break
            _, jac, t_lo = sym.residual_jac(q, par, t_guess)
            q = q - np.linalg.solve(np.asarray(jac, float), res)
            t_guess = float(t_lo)
            res, step = _adaptive_residual(q, speed, settings, p_hip, foot_y, params)
            polish_iterations += 1
    err = periodicity_error(step)
    if step.min_spring_force < -1e-6:
        raise InfeasibleError(f"gait at speed {speed:g} m/s: the leg unloads before liftoff")
    if err > settings.periodicity_tol:
        raise SolverError(f"gait at speed {speed:g} m/s is periodic only to {err:.2e} "
                          f"(gait.periodicity_tol = {settings.periodicity_tol:g})")
    return _make_gait(speed, settings, q, step, err, iterations,
                      time.perf_counter() - t_start, polish_iterations)


def _make_gait(speed: float, settings: GaitSettings, q: np.ndarray, step: StepSimulation,
               err: float, iterations: int, solve_time: float, polish_iterations: int) -> Gait:
    return Gait(
        speed=speed, leg=settings.stance_leg,
        tof_position=_vec(step.tof_position), tof_velocity=_vec(step.tof_velocity),
        theta=float(q[2]), phi=float(q[3]), l_td=settings.l_td, k_s=settings.k_s,
        p_hip=settings.p_hip(),
        touchdown_height=float(step.touchdown_position[2]),
        touchdown_span=float(step.foot[0] - step.touchdown_position[0]),
        touchdown_position=_vec(step.touchdown_position),
        touchdown_velocity=_vec(step.touchdown_velocity),
        foot_position=_vec(step.foot), rest_length=step.rest_length,
        stance_time=step.stance_time, flight_time=step.t_fall + step.t_rise,
        peak_vertical_grf=step.peak_vertical_grf, min_com_height=step.min_com_height,
        liftoff_position=_vec(step.liftoff_position),
        liftoff_velocity=_vec(step.liftoff_velocity),
        next_tof_position=_vec(step.next_tof_position),
        next_tof_velocity=_vec(step.next_tof_velocity),
        step_length=float(step.next_tof_position[0] - step.tof_position[0]),
        step_width=settings.step_width, periodicity_error=err, iterations=iterations,
        solve_time=solve_time, polish_iterations=polish_iterations)
