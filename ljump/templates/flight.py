"""Closed-form ballistic flight of the CoM (CasADi-symbolic or numeric).

Positions [m], velocities [m/s], times [s], gravity magnitude g [m/s^2] acting along -z.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
from ljump.errors import InfeasibleError
from ljump.templates._backend import ArrayLike, is_symbolic, to_casadi, to_output


def flight_state(p0: ArrayLike, v0: ArrayLike, t: ArrayLike, g: float = 9.81) -> tuple[Any, Any]:
    """CoM position and velocity a time t [s] after the flight state (p0, v0)."""
    sym = is_symbolic(p0, v0, t, g)
    p0c, v0c, tc = to_casadi(p0), to_casadi(v0), to_casadi(t)
    grav = ca.vertcat(0, 0, -to_casadi(g))
    p = p0c + v0c * tc + 0.5 * grav * tc**2
    v = v0c + grav * tc
    return to_output(p, sym), to_output(v, sym)


def time_to_height(
    p0z: ArrayLike, v0z: ArrayLike, z: ArrayLike, g: float = 9.81, descending: bool = True
) -> Any:
    """Time [s] until the CoM height p0z + v0z t - g t^2/2 equals z.

    ``descending=True`` picks the root on the falling branch (later root), ``False`` the rising
    branch (earlier root; negative if z was already passed). Numeric inputs raise
    :class:`InfeasibleError` if z lies above the apex; symbolic ones then give NaN (the NLP
    must keep the touchdown height below the apex).
    """
    sym = is_symbolic(p0z, v0z, z, g)
    a, b, zc, gc = to_casadi(p0z), to_casadi(v0z), to_casadi(z), to_casadi(g)
    disc = b**2 + 2 * gc * (a - zc)
    if not sym and float(disc) < 0.0:
        apex_z = float(a + b**2 / (2 * gc))
        raise InfeasibleError(
            f"flight never reaches height {float(zc):.4f} m: apex is at {apex_z:.4f} m"
        )
    root = ca.sqrt(disc)
    t = (b + root) / gc if descending else (b - root) / gc
    return to_output(t, sym)


def apex(p0: ArrayLike, v0: ArrayLike, g: float = 9.81) -> tuple[Any, Any, Any]:
    """(t_apex [s], p_apex, v_apex) of the flight parabola through (p0, v0).

    t_apex = v0z / g is negative if the state is already past its apex.
    """
    sym = is_symbolic(p0, v0, g)
    v0c = to_casadi(v0)
    t_apex = v0c[2] / to_casadi(g)
    p, v = flight_state(p0, v0, t_apex if sym else float(t_apex), g)
    return to_output(t_apex, sym), p, v


def flight_span(p0: ArrayLike, v0: ArrayLike, z_end: ArrayLike, g: float = 9.81) -> Any:
    """Horizontal distance [m] along x from (p0, v0) to the descending crossing of z_end."""
    t = time_to_height(to_casadi(p0)[2], to_casadi(v0)[2], z_end, g, descending=True)
    sym = is_symbolic(p0, v0, z_end, g)
    dist = to_casadi(v0)[0] * to_casadi(t)
    return to_output(dist, sym)
