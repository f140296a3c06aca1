"""One 3D-SLIP running step, TOF -> touchdown -> stance -> liftoff -> next TOF, discretized.

The flights are closed form (:mod:`ljump.templates.flight`, :mod:`ljump.templates.touchdown`);
the stance is integrated with explicit RK4 (``intervals`` x ``substeps`` steps over a free
stance time). The 3D-SLIP stance is smooth and non-stiff (sqrt(k_s/m) ~ 17 rad/s), so RK4 with
~1 ms steps is accurate to ~1e-9; the gait solver still re-checks every answer with the
adaptive integrator of :mod:`ljump.integrate`.

Everything here is symbolic CasADi: the same building blocks give the multiple-shooting NLP of
:mod:`ljump.gait.running` and the apex return map (single shooting with the liftoff time from
a Newton root-finder, so its Jacobian is exact by the implicit-function theorem).

Units: positions [m], velocities [m/s], angles [rad], stiffness [N/m], times [s].
The step controls are u = [theta, phi, l_td, k_s] of eq. (12) and the 3D-SLIP stance.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from ljump.templates.flight import apex, time_to_height
from ljump.templates.params import ModelParams
from ljump.templates.slip3d import slip3d_stance
from ljump.templates.touchdown import foot_position, touchdown_height, touchdown_state

#: Names of the return-map state (top of flight, vz = 0 by definition) and controls.
TOF_NAMES: tuple[str, ...] = ("z", "vx", "vy")
TOF_UNITS: tuple[str, ...] = ("m", "m/s", "m/s")
CONTROL_NAMES: tuple[str, ...] = ("theta", "phi", "l_td", "k_s")
CONTROL_UNITS: tuple[str, ...] = ("rad", "rad", "m", "N/m")


def stance_interval(params: ModelParams, substeps: int) -> ca.Function:
    """SX Function 'slip3d_rk4_interval'(x[6], p[2], h) -> x_next: ``substeps`` RK4 steps.

    x is the foot-relative stance state, p = [k_s, r0], h the interval duration [s].
    One small SX function per interval keeps the NLP structured (DESIGN section 6).
    """
    dyn = slip3d_stance(params)
    x = ca.SX.sym("x", 6)
    p = ca.SX.sym("p", 2)
    h = ca.SX.sym("h")
    dt = h / substeps
    xk = x
    for _ in range(substeps):
        k1 = dyn(xk, p)[0]
        k2 = dyn(xk + dt / 2 * k1, p)[0]
        k3 = dyn(xk + dt / 2 * k2, p)[0]
        k4 = dyn(xk + dt * k3, p)[0]
        xk = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("slip3d_rk4_interval", [x, p, h], [xk], ["x", "p", "h"], ["x_next"])


def touchdown(p_tof: Any, v_tof: Any, u: Any, p_hip: Any, params: ModelParams) -> dict[str, Any]:
    """Closed-form flight from a TOF state (vz = 0) to touchdown, and the stance start.

    Returns t_fall [s], p_c / v_c (world CoM at TD), p_f (world foot, z = 0), x0 (stance state,
    foot-relative) and r0 (CoM-to-foot leg length at TD = spring rest length [m]).
    Symbolic inputs stay symbolic; the caller must keep touchdown height < TOF height.
    """
    theta, phi, l_td = u[0], u[1], u[2]
    h_td = touchdown_height(theta, l_td, p_hip)
    t_fall = time_to_height(p_tof[2], v_tof[2], h_td, params.g, descending=True)
    grav = ca.vertcat(0, 0, -params.g)
    p_c = p_tof + v_tof * t_fall + 0.5 * grav * t_fall**2
    v_c = v_tof + grav * t_fall
    p_f = foot_position(p_c, theta, phi, l_td, p_hip)
    x0, geom = touchdown_state("slip3d", p_c, v_c, p_f, params)
    return {"t_fall": t_fall, "p_c": p_c, "v_c": v_c, "p_f": p_f, "x0": x0, "r0": geom["r0"],
            "touchdown_height": h_td}


def liftoff_to_tof(p_lo: Any, v_lo: Any, params: ModelParams) -> dict[str, Any]:
    """Closed-form flight from liftoff (world state) to the next top of flight.

    Returns t_rise [s] (negative if vz < 0 at liftoff: the solver forbids that), p_tof, v_tof.
    """
    t_rise, p_tof, v_tof = apex(p_lo, v_lo, params.g)
    return {"t_rise": t_rise, "p_tof": p_tof, "v_tof": v_tof}


def shoot_stance(interval: ca.Function, x0: Any, p: Any, stance_time: Any,
                 intervals: int) -> list[Any]:
    """Single shooting: the stance states at the ``intervals + 1`` uniform nodes."""
    h = stance_time / intervals
    xs = [x0]
    for _ in range(intervals):
        xs.append(interval(xs[-1], p, h))
    return xs


def step_expressions(tof: ca.SX, u: ca.SX, t_stance: ca.SX, p_hip: tuple[float, float, float],
                      params: ModelParams, intervals: int, substeps: int) -> dict[str, ca.SX]:
    """Step from TOF [z, vx, vy] at (x, y) = (0, 0) with controls u and stance time t_stance."""
    interval = stance_interval(params, substeps)
    p_tof = ca.vertcat(0, 0, tof[0])
    v_tof = ca.vertcat(tof[1], tof[2], 0)
    td = touchdown(p_tof, v_tof, u, ca.DM(p_hip), params)
    p_stance = ca.vertcat(u[3], td["r0"])
    x_lo = shoot_stance(interval, td["x0"], p_stance, t_stance, intervals)[-1]
    p_lo = x_lo[0:3] + td["p_f"]
    v_lo = x_lo[3:6]
    nxt = liftoff_to_tof(p_lo, v_lo, params)
    return {
        "liftoff_residual": ca.norm_2(x_lo[0:3]) - td["r0"],
        "tof_next": ca.vertcat(nxt["p_tof"][2], nxt["v_tof"][0], nxt["v_tof"][1]),
        "lateral_shift": nxt["p_tof"][1],
        "step_length": nxt["p_tof"][0],
        "foot_offset": td["p_f"] - p_tof,
        "flight_time": td["t_fall"] + nxt["t_rise"],
    }


def apex_return_map(params: ModelParams, p_hip: tuple[float, float, float], *,
                    intervals: int = 30, substeps: int = 4,
                    stance_time_guess: float = 0.17) -> ca.Function:
    """Apex-to-apex return map of one 3D-SLIP step, ``ca.Function 'apex_return_map'``.

    Inputs: ``tof`` = [z, vx, vy] (TOF height [m], forward and lateral velocity [m/s], vz = 0)
    and ``u`` = [theta, phi, l_td, k_s] ([rad], [rad], [m], [N/m]) of the stance leg whose hip
    sits at ``p_hip`` (CoM-to-hip [m], e.g. [0, -0.09, 0] for the right leg).
    Outputs: ``tof_next`` = [z, vx, vy] at the next TOF; ``tof_next_mirrored`` = the same with
    vy negated (a periodic two-step gait is a fixed point of tof -> tof_next_mirrored);
    ``lateral_shift`` / ``step_length`` = y / x displacement TOF -> next TOF [m];
    ``foot_offset`` = foot - TOF CoM position (3) [m]; ``stance_time`` [s]; ``flight_time`` =
    TOF -> TD plus LO -> next TOF [s].

    The stance is the same RK4 discretization as :func:`ljump.gait.running.solve_gait`; the
    liftoff time solves |p_c - p_f| = r0 with Newton started at ``stance_time_guess`` [s] (use
    the gait's stance time; the trivial root t = 0 is never reached from a good guess).
    Derivatives through the root-finder are exact (implicit-function theorem), so
    :func:`return_map_jacobian` gives the exact Jacobian of this discretized map.
    """
    tof = ca.SX.sym("tof", 3)
    u = ca.SX.sym("u", 4)
    t_stance = ca.SX.sym("t_stance")
    expr = step_expressions(tof, u, t_stance, p_hip, params, intervals, substeps)
    residual = ca.Function("liftoff_residual", [t_stance, ca.vertcat(tof, u)],
                           [expr["liftoff_residual"]])
    solver = ca.rootfinder("liftoff_time", "newton", residual,
                           {"abstol": 1e-14, "max_iter": 50, "error_on_fail": True})
    names = ["tof_next", "lateral_shift", "step_length", "foot_offset", "flight_time"]
    step = ca.Function("step_outputs", [tof, u, t_stance], [expr[n] for n in names])

    tof_mx = ca.MX.sym("tof", 3)
    u_mx = ca.MX.sym("u", 4)
    t_lo = solver(stance_time_guess, ca.vertcat(tof_mx, u_mx))
    outs = step(tof_mx, u_mx, t_lo)
    tof_next = outs[0]
    mirrored = ca.vertcat(tof_next[0], tof_next[1], -tof_next[2])
    return ca.Function(
        "apex_return_map", [tof_mx, u_mx],
        [tof_next, mirrored, outs[1], outs[2], outs[3], t_lo, outs[4]],
        ["tof", "u"],
        ["tof_next", "tof_next_mirrored", "lateral_shift", "step_length", "foot_offset",
         "stance_time", "flight_time"])


def return_map_jacobian(return_map: ca.Function) -> ca.Function:
    """Exact Jacobian of an :func:`apex_return_map`, ``ca.Function 'apex_return_map_jacobian'``.

    Inputs ``tof`` (3), ``u`` (4); outputs ``tof_next`` (3), ``d_tof`` = d tof_next / d tof
    (3x3) and ``d_u`` = d tof_next / d u (3x4), in the units of TOF_UNITS / CONTROL_UNITS
    (note k_s in N/m: d/dk_s entries are per N/m).
    """
    tof = ca.MX.sym("tof", 3)
    u = ca.MX.sym("u", 4)
    nxt = return_map(tof=tof, u=u)["tof_next"]
    return ca.Function("apex_return_map_jacobian", [tof, u],
                       [nxt, ca.jacobian(nxt, tof), ca.jacobian(nxt, u)],
                       ["tof", "u"], ["tof_next", "d_tof", "d_u"])
