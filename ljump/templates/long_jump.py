"""Long Jump 3D-SLIP stance dynamics: eqs. (5)-(8) and Table II of the paper.

Two masses: m1 slides along the massless leg at radius r1 and is driven by the actuated
spring f_s = k_s (r1_0 + l_a - r1) (eq. 5); the leg mass m2 is tied to its rest point
r2 r_hat on the leg by the nonlinear spring-damper of eq. (8), written in the leg frame
R = [x2 y2 r_hat] (eq. 6). The foot is a soft point contact, so the leg's inertial angular
velocity is omega = [wx, wy, 0].

State x (14), foot-relative:
  r1 [m], r1' [m/s], q = [w, x, y, z] of R (4) [-], wx, wy [rad/s],
  p2' (3, m2 offset in the leg frame) [m], p2'' (3, its rate in the leg frame) [m/s].
Parameters p = [k_s [N/m], b_a [m/rad], r1_0 [m], theta_c0 [rad]].

Table II's ``\\dot r_1`` is read as the second derivative of r1 (it is an acceleration).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from ljump.templates._backend import ArrayLike, is_symbolic, to_casadi, to_output
from ljump.templates.params import ModelParams
from ljump.templates.quat import quat_rate, quat_to_rotation
from ljump.templates.slip3d import sagittal_leg_angle

STATE_NAMES: tuple[str, ...] = (
    "r1", "r1_dot", "qw", "qx", "qy", "qz", "wx", "wy",
    "p2x", "p2y", "p2z", "p2x_dot", "p2y_dot", "p2z_dot",
)
STATE_UNITS: tuple[str, ...] = (
    "m", "m/s", "-", "-", "-", "-", "rad/s", "rad/s",
    "m", "m", "m", "m/s", "m/s", "m/s",
)
PARAM_NAMES: tuple[str, ...] = ("k_s", "b_a", "r1_0", "theta_c0")
PARAM_UNITS: tuple[str, ...] = ("N/m", "m/rad", "m", "rad")
OUTPUT_NAMES: tuple[str, ...] = (
    "xdot", "com_position", "com_velocity", "grf", "spring_force", "leg_length", "theta_c",
    "spring_grf_z", "p1", "p2", "v1", "v2",
)
N_STATE = 14


def smooth_abs_pow(p: Any, c: float, eps: float) -> Any:
    """Smooth stand-in for |p|^c with a finite Hessian at p = 0 (CasADi expression).

    The exact |p|^c (c = 2.8) is C^2, but automatic differentiation evaluates its second
    derivative at p = 0 as 0 * inf = NaN -- and p'_2 = 0 is the touchdown state.
    For c >= 2 we use p^2 (p^2 + eps^2)^((c-2)/2): exactly 0 at p = 0, relative error
    ~ (c-2)/2 (eps/p)^2 for |p| >> eps, smooth everywhere. For 0 < c < 2 we use
    (p^2 + eps^2)^(c/2) - eps^c; c = 0 gives 1.
    """
    if c == 0.0:
        return 1.0 + 0.0 * p
    if c >= 2.0:
        return p**2 * (p**2 + eps**2) ** ((c - 2.0) / 2.0)
    return (p**2 + eps**2) ** (c / 2.0) - eps**c


def _split(x: Any) -> tuple[Any, Any, Any, Any, Any, Any]:
    """(r1, r1_dot, q, omega (3, z=0), p2', p2'_dot) from a 14-state column."""
    omega = ca.vertcat(x[6], x[7], 0)
    return x[0], x[1], x[2:6], omega, x[8:11], x[11:14]


def long_jump_kinematics(x: ArrayLike, params: ModelParams) -> dict[str, Any]:
    """Positions/velocities of a Long Jump state (foot-relative), symbolic or numeric.

    Returns dict with R (3x3), r_hat, omega, p1, p2, v1, v2, com_position, com_velocity
    [m, m/s]; Table II kinematics p1 = r1 r_hat, p2 = r2 r_hat + R p2',
    v1 = r1' r_hat + omega x p1, v2 = omega x p2 + R p2''.
    """
    sym = is_symbolic(x)
    xc = to_casadi(x)
    r1, r1d, q, omega, p2b, p2bd = _split(xc)
    rot = to_casadi(quat_to_rotation(q))
    r_hat = rot[:, 2]
    p1 = r1 * r_hat
    p2 = params.r2 * r_hat + ca.mtimes(rot, p2b)
    v1 = r1d * r_hat + ca.cross(omega, p1)
    v2 = ca.cross(omega, p2) + ca.mtimes(rot, p2bd)
    m = params.m
    out = {
        "R": rot, "r_hat": r_hat, "omega": omega, "p1": p1, "p2": p2, "v1": v1, "v2": v2,
        "com_position": (params.m1 * p1 + params.m2 * p2) / m,
        "com_velocity": (params.m1 * v1 + params.m2 * v2) / m,
    }
    return {k: to_output(v, sym) for k, v in out.items()}


def long_jump_stance(params: ModelParams) -> ca.Function:
    """CasADi Function 'long_jump_stance'(x[14], p[4]) -> named outputs (OUTPUT_NAMES).

    Outputs: xdot (14); com_position/com_velocity of the combined CoM (foot-relative) [m, m/s];
    grf = m1 (a1 - g) + m2 (a2 - g) [N] (g the gravity vector; it carries the passive peak);
    spring_force f_s [N] (eq. 5); leg_length |p_c| of the combined CoM [m]; theta_c [rad]
    (eq. 3 for r_hat); spring_grf_z = f_s r_hat_z [N]; p1, p2, v1, v2 of the two masses.
    """
    x = ca.SX.sym("x", N_STATE)
    p = ca.SX.sym("p", 4)
    k_s, b_a, r1_0, theta_c0 = p[0], p[1], p[2], p[3]
    m1, m2 = params.m1, params.m2
    grav = ca.DM(params.gravity())

    r1, r1d, q, omega, p2b, p2bd = _split(x)
    kin = long_jump_kinematics(x, params)
    rot, r_hat, p1, p2, v1, v2 = (kin[k] for k in ("R", "r_hat", "p1", "p2", "v1", "v2"))

    theta_c = sagittal_leg_angle(r_hat)
    l_a = b_a * (theta_c - theta_c0)
    f_s = k_s * (r1_0 + l_a - r1)

    # Eq. (8), coordinate-decoupled in the leg frame.
    eps = params.damper_epsilon
    f2_leg = ca.vertcat(*[
        -(params.k2 * p2b[i] + params.d2 * p2bd[i]) * smooth_abs_pow(p2b[i], params.c2, eps)
        for i in range(3)
    ])
    f2 = ca.mtimes(rot, f2_leg)

    # Angular momentum balance of the massless leg + m1 about the foot (Table II).
    w_x_p1 = ca.cross(omega, p1)
    beta = (m1 * ca.cross(p1, grav) - ca.cross(p2, f2)
            - m1 * ca.cross(p1, 2 * r1d * ca.cross(omega, r_hat) + ca.cross(omega, w_x_p1)))
    # I = m1 S(p1) S(p1)^T = m1 (|p1|^2 I - p1 p1^T); its x-y block inverted in closed form
    # (determinant m1^2 |p1|^2 p1z^2, non-singular unless the leg is horizontal).
    n2 = ca.dot(p1, p1)
    ixx = m1 * (n2 - p1[0] ** 2)
    iyy = m1 * (n2 - p1[1] ** 2)
    ixy = -m1 * p1[0] * p1[1]
    det = ixx * iyy - ixy**2
    wdx = (iyy * beta[0] - ixy * beta[1]) / det
    wdy = (ixx * beta[1] - ixy * beta[0]) / det
    omega_dot = ca.vertcat(wdx, wdy, 0)

    r1dd = f_s / m1 + ca.dot(r_hat, grav) - ca.dot(r_hat, ca.cross(omega, w_x_p1))
    r_p2bd = ca.mtimes(rot, p2bd)
    coriolis2 = (ca.cross(omega_dot, p2) + ca.cross(omega, ca.cross(omega, p2))
                 + 2 * ca.cross(omega, r_p2bd))
    p2bdd = ca.mtimes(rot.T, f2 / m2 + grav) - ca.mtimes(rot.T, coriolis2)

    qdot = quat_rate(q, omega)
    xdot = ca.vertcat(r1d, r1dd, qdot, wdx, wdy, p2bd, p2bdd)

    a1 = r1dd * r_hat + 2 * r1d * ca.cross(omega, r_hat) + ca.cross(omega_dot, p1) \
        + ca.cross(omega, w_x_p1)
    a2 = coriolis2 + ca.mtimes(rot, p2bdd)
    grf = m1 * (a1 - grav) + m2 * (a2 - grav)

    com = kin["com_position"]
    outs = [xdot, com, kin["com_velocity"], grf, f_s, ca.norm_2(com), theta_c,
            f_s * r_hat[2], p1, p2, v1, v2]
    return ca.Function("long_jump_stance", [x, p], outs, ["x", "p"], list(OUTPUT_NAMES))


def long_jump_momentum(x: ArrayLike, params: ModelParams) -> Any:
    """Total linear momentum m1 v1 + m2 v2 [kg m/s] of a Long Jump state."""
    kin = long_jump_kinematics(x, params)
    sym = is_symbolic(x)
    mom = params.m1 * to_casadi(kin["v1"]) + params.m2 * to_casadi(kin["v2"])
    return to_output(mom, sym)
