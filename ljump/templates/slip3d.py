"""Point-mass 3D-SLIP stance dynamics (the steady-running template).

State x = [p_c (3), v_c (3)]: CoM position relative to the foot (anchor at the origin) [m]
and CoM velocity [m/s]. Parameters p = [k_s, r0]: leg stiffness [N/m] and rest length [m].
The point mass is m = m1 + m2 of :class:`ModelParams`.
"""

from __future__ import annotations

import casadi as ca

from ljump.templates.params import ModelParams

STATE_NAMES: tuple[str, ...] = ("x", "y", "z", "vx", "vy", "vz")
STATE_UNITS: tuple[str, ...] = ("m", "m", "m", "m/s", "m/s", "m/s")
PARAM_NAMES: tuple[str, ...] = ("k_s", "r0")
PARAM_UNITS: tuple[str, ...] = ("N/m", "m")
OUTPUT_NAMES: tuple[str, ...] = (
    "xdot",
    "com_position",
    "com_velocity",
    "grf",
    "spring_force",
    "leg_length",
    "theta_c",
    "spring_grf_z",
)


def sagittal_leg_angle(direction: ca.SX) -> ca.SX:
    """Eq. (3): leg angle from vertical projected on the x-z plane [rad], atan2(x.r, z.r)."""
    return ca.atan2(direction[0], direction[2])


def point_mass_stance_outputs(
    pos: ca.SX, vel: ca.SX, f_s: ca.SX, params: ModelParams
) -> list[ca.SX]:
    """Outputs shared by the point-mass models, given the spring force f_s [N] along r_hat.

    Returns [xdot, com_position, com_velocity, grf, spring_force, leg_length, theta_c,
    spring_grf_z]; grf = f_s r_hat [N] is the force the ground applies (m (a - g)).
    """
    r = ca.norm_2(pos)
    r_hat = pos / r
    grav = ca.DM(params.gravity())
    grf = f_s * r_hat
    acc = grf / params.m + grav
    xdot = ca.vertcat(vel, acc)
    return [xdot, pos, vel, grf, f_s, r, sagittal_leg_angle(r_hat), f_s * r_hat[2]]


def slip3d_stance(params: ModelParams) -> ca.Function:
    """CasADi Function 'slip3d_stance'(x[6], p[2]) -> named outputs (see OUTPUT_NAMES).

    Dynamics: p_c'' = f_s/m r_hat + g with f_s = k_s (r0 - |p_c|) [N].
    theta_c [rad] is the sagittal leg angle of eq. (3); spring_grf_z = f_s r_hat_z [N].
    """
    x = ca.SX.sym("x", 6)
    p = ca.SX.sym("p", 2)
    pos, vel = x[0:3], x[3:6]
    k_s, r0 = p[0], p[1]
    f_s = k_s * (r0 - ca.norm_2(pos))
    outs = point_mass_stance_outputs(pos, vel, f_s, params)
    return ca.Function("slip3d_stance", [x, p], outs, ["x", "p"], list(OUTPUT_NAMES))


def slip3d_energy(x: ca.DM, p: ca.DM, params: ModelParams) -> float:
    """Total mechanical energy [J] of a 3D-SLIP stance state (kinetic + gravity + spring)."""
    x = ca.DM(x)
    p = ca.DM(p)
    r = float(ca.norm_2(x[0:3]))
    kin = 0.5 * params.m * float(ca.dot(x[3:6], x[3:6]))
    pot = params.m * params.g * float(x[2])
    spring = 0.5 * float(p[0]) * (float(p[1]) - r) ** 2
    return kin + pot + spring
