"""Leg Extension 3D-SLIP stance dynamics, eqs. (1)-(4) of the paper.

A point mass m = m1 + m2 on a massless leg: a linear spring k_s in series with a linear
actuator of length l_a = b_a (theta_c - theta_c0), theta_c the sagittal leg angle of eq. (3).
State x = [p_c (3, foot-relative) [m], v_c (3) [m/s]] as in :mod:`slip3d`.
Parameters p = [k_s [N/m], b_a [m/rad], r0 [m], theta_c0 [rad]] (r0, theta_c0: leg length
and sagittal leg angle at touchdown, so that f_s = 0 and l_a = 0 at touchdown).
"""

from __future__ import annotations

import casadi as ca

from ljump.templates.params import ModelParams
from ljump.templates.slip3d import (
    OUTPUT_NAMES,
    STATE_NAMES,
    STATE_UNITS,
    point_mass_stance_outputs,
    sagittal_leg_angle,
)

PARAM_NAMES: tuple[str, ...] = ("k_s", "b_a", "r0", "theta_c0")
PARAM_UNITS: tuple[str, ...] = ("N/m", "m/rad", "m", "rad")

__all__ = ["OUTPUT_NAMES", "PARAM_NAMES", "PARAM_UNITS", "STATE_NAMES", "STATE_UNITS",
           "leg_extension_stance"]


def leg_extension_stance(params: ModelParams) -> ca.Function:
    """CasADi Function 'leg_extension_stance'(x[6], p[4]) -> outputs as :func:`slip3d_stance`.

    f_s = k_s (r0 + l_a - r) (eq. 1), p_c'' = f_s/m r_hat + g (eq. 2),
    l_a = b_a (theta_c - theta_c0) (eq. 4) with theta_c = atan2(x.r_hat, z.r_hat) (eq. 3).
    With b_a = 0 this is exactly the 3D-SLIP.
    """
    x = ca.SX.sym("x", 6)
    p = ca.SX.sym("p", 4)
    pos, vel = x[0:3], x[3:6]
    k_s, b_a, r0, theta_c0 = p[0], p[1], p[2], p[3]
    r = ca.norm_2(pos)
    l_a = b_a * (sagittal_leg_angle(pos / r) - theta_c0)
    f_s = k_s * (r0 + l_a - r)
    outs = point_mass_stance_outputs(pos, vel, f_s, params)
    return ca.Function("leg_extension_stance", [x, p], outs, ["x", "p"], list(OUTPUT_NAMES))
