"""Foot placement (eq. 12) and the flight -> stance -> flight maps of the templates.

All functions accept CasADi SX/MX (returning expressions of the same kind, so they can sit
inside an NLP) or numbers (returning NumPy arrays / floats). Positions [m], velocities [m/s],
angles [rad]. Stance states are foot-relative (foot at the origin).

Conventions for the Long Jump touchdown (paper footnote 1, DESIGN section 3):

* m2 sits on the leg at its rest point r2 r_hat, p'_2 = 0.
* r1 is chosen so the *combined* CoM (m1 r1 + m2 r2) r_hat / m is the flight CoM.
* ``m2_touchdown_velocity='com'`` (default): both masses move with the CoM velocity v_c.
  r1' and omega = [wx, wy, 0] solve v1 = r1' r_hat + omega x p1 = v_c (3x3 linear system),
  and p'_2' = R^T (v_c - omega x p2): m2 slides relative to the (slower) leg point, which is
  what decelerates it in the foot plant and produces the passive GRF peak.
* ``m2_touchdown_velocity='leg'``: m2 is carried rigidly by the rotating leg, p'_2' = 0;
  r1' and omega are chosen so the total momentum m1 v1 + m2 omega x p2 equals m v_c
  (m1's velocity then differs from v_c). Much smaller passive peak.
* ``leg_twist`` fixes x2, y2 about r_hat (they matter because eq. 8 is decoupled per axis):
  ``'min_rotation'``: R is the smallest rotation taking z to r_hat (axis z x r_hat);
  ``'pitch_roll'``: R = Ry(theta_c) Rx(alpha) -- roll alpha about x, then pitch about y by the
  sagittal leg angle theta_c; x2 = [cos theta_c, 0, -sin theta_c] stays in the x-z plane.
  Both coincide for a sagittal leg (r_hat_y = 0).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from ljump.errors import ConfigError
from ljump.templates._backend import ArrayLike, is_symbolic, to_casadi, to_output
from ljump.templates.flight import flight_state, time_to_height
from ljump.templates.params import ModelParams
from ljump.templates.quat import quat_multiply, quat_to_rotation
from ljump.templates.registry import MODELS

LEG_TWISTS: tuple[str, ...] = ("min_rotation", "pitch_roll")
M2_TOUCHDOWN_VELOCITIES: tuple[str, ...] = ("com", "leg")


def _leg_vector(theta: Any, phi: Any, l_td: Any) -> Any:
    """Hip-to-foot vector l_td [sin th cos ph, -sin th sin ph, -cos th] of eq. (12)."""
    return l_td * ca.vertcat(ca.sin(theta) * ca.cos(phi), -ca.sin(theta) * ca.sin(phi),
                             -ca.cos(theta))


def foot_position(p_c: ArrayLike, theta: ArrayLike, phi: ArrayLike, l_td: ArrayLike,
                  p_hip: ArrayLike) -> Any:
    """Eq. (12): foot p_f = p_c + p_hip + l_td [sin th cos ph, -sin th sin ph, -cos th] [m]."""
    sym = is_symbolic(p_c, theta, phi, l_td, p_hip)
    pf = to_casadi(p_c) + to_casadi(p_hip) + _leg_vector(
        to_casadi(theta), to_casadi(phi), to_casadi(l_td))
    return to_output(pf, sym)


def touchdown_height(theta: ArrayLike, l_td: ArrayLike, p_hip: ArrayLike) -> Any:
    """CoM height [m] at which the foot of eq. (12) touches the ground z = 0.

    p_c,z = l_td cos(theta) - p_hip,z (independent of phi).
    """
    sym = is_symbolic(theta, l_td, p_hip)
    h = to_casadi(l_td) * ca.cos(to_casadi(theta)) - to_casadi(p_hip)[2]
    return to_output(h, sym)


def tof_to_touchdown(p_tof: ArrayLike, v_tof: ArrayLike, theta: ArrayLike, phi: ArrayLike,
                     l_td: ArrayLike, p_hip: ArrayLike, g: float = 9.81) -> dict[str, Any]:
    """Ballistic flight from a flight state (e.g. top of flight) to touchdown, closed form.

    Returns dict t_flight [s], p_c, v_c (CoM at touchdown, world) and p_f (foot, world,
    z = 0). The touchdown is the descending crossing of :func:`touchdown_height`; numeric
    inputs raise InfeasibleError if the CoM never gets that high.
    """
    h = touchdown_height(theta, l_td, p_hip)
    pz, vz = to_casadi(p_tof)[2], to_casadi(v_tof)[2]
    sym = is_symbolic(p_tof, v_tof, theta, phi, l_td, p_hip, g)
    if not sym:
        pz, vz, h = float(pz), float(vz), float(h)
    t = time_to_height(pz, vz, h, g, descending=True)
    p_c, v_c = flight_state(p_tof, v_tof, t, g)
    p_f = foot_position(p_c, theta, phi, l_td, p_hip)
    return {"t_flight": t, "p_c": p_c, "v_c": v_c, "p_f": p_f}


def _solve3(a: Any, b: Any, c: Any, v: Any) -> tuple[Any, Any, Any]:
    """Cramer's rule for [a b c] x = v (3x3 by column vectors), symbolic-friendly."""
    det = ca.dot(a, ca.cross(b, c))
    return (ca.dot(v, ca.cross(b, c)) / det, ca.dot(a, ca.cross(v, c)) / det,
            ca.dot(a, ca.cross(b, v)) / det)


def leg_quaternion(r_hat: ArrayLike, leg_twist: str = "min_rotation") -> Any:
    """Unit quaternion [w, x, y, z] of R = [x2 y2 r_hat] for a unit leg direction r_hat.

    See the module docstring for the two ``leg_twist`` conventions.
    """
    if leg_twist not in LEG_TWISTS:
        raise ConfigError(f"leg_twist = {leg_twist!r}: allowed {', '.join(LEG_TWISTS)}")
    sym = is_symbolic(r_hat)
    r = to_casadi(r_hat)
    if leg_twist == "min_rotation":
        # q = [1 + z.r, z x r] normalised: half-angle construction of the shortest arc.
        q = ca.vertcat(1 + r[2], -r[1], r[0], 0) / ca.sqrt(2 * (1 + r[2]))
    else:
        alpha = ca.atan2(-r[1], ca.sqrt(r[0] ** 2 + r[2] ** 2))
        pitch = ca.atan2(r[0], r[2])
        q_pitch = ca.vertcat(ca.cos(pitch / 2), 0, ca.sin(pitch / 2), 0)
        q_roll = ca.vertcat(ca.cos(alpha / 2), ca.sin(alpha / 2), 0, 0)
        q = to_casadi(quat_multiply(q_pitch, q_roll))
    return to_output(q, sym)


def touchdown_state(model: str, p_c: ArrayLike, v_c: ArrayLike, p_f: ArrayLike,
                    params: ModelParams, leg_twist: str = "min_rotation",
                    m2_touchdown_velocity: str = "com") -> tuple[Any, dict[str, Any]]:
    """Stance initial state (foot-relative) and geometric stance parameters at touchdown.

    ``model`` in MODELS. Returns ``(x0, geometry)``:

    * slip3d: x0 = [p_c - p_f, v_c] (6); geometry {'r0'} (leg length at TD [m]).
    * leg_extension: same x0; geometry {'r0', 'theta_c0'} (sagittal leg angle at TD [rad]).
    * long_jump: x0 (14) per the module docstring; geometry {'r1_0', 'theta_c0'}.

    Use :func:`stance_parameters` to assemble the stance Function's p vector.
    """
    if model not in MODELS:
        raise ConfigError(f"model = {model!r}: allowed {', '.join(MODELS)}")
    if m2_touchdown_velocity not in M2_TOUCHDOWN_VELOCITIES:
        raise ConfigError(f"m2_touchdown_velocity = {m2_touchdown_velocity!r}: allowed "
                          f"{', '.join(M2_TOUCHDOWN_VELOCITIES)}")
    sym = is_symbolic(p_c, v_c, p_f)
    rel = to_casadi(p_c) - to_casadi(p_f)
    vel = to_casadi(v_c)
    length = ca.norm_2(rel)
    r_hat = rel / length
    theta_c0 = ca.atan2(r_hat[0], r_hat[2])
    if model == "slip3d":
        return to_output(ca.vertcat(rel, vel), sym), {"r0": to_output(length, sym)}
    if model == "leg_extension":
        geom = {"r0": to_output(length, sym), "theta_c0": to_output(theta_c0, sym)}
        return to_output(ca.vertcat(rel, vel), sym), geom

    m1, m2, r2, m = params.m1, params.m2, params.r2, params.m
    r1 = (m * length - m2 * r2) / m1
    q = to_casadi(leg_quaternion(r_hat, leg_twist))
    rot = to_casadi(quat_to_rotation(q))
    p1 = r1 * r_hat
    p2 = r2 * r_hat
    ex, ey = ca.DM([1, 0, 0]), ca.DM([0, 1, 0])
    if m2_touchdown_velocity == "com":
        r1d, wx, wy = _solve3(r_hat, ca.cross(ex, p1), ca.cross(ey, p1), vel)
        omega = ca.vertcat(wx, wy, 0)
        p2bd = ca.mtimes(rot.T, vel - ca.cross(omega, p2))
    else:
        lever = m1 * r1 + m2 * r2  # = m |p_c|
        r1d, wx, wy = _solve3(m1 * r_hat, lever * ca.cross(ex, r_hat),
                              lever * ca.cross(ey, r_hat), m * vel)
        p2bd = ca.DM.zeros(3)
    x0 = ca.vertcat(r1, r1d, q, wx, wy, ca.DM.zeros(3), p2bd)
    geom = {"r1_0": to_output(r1, sym), "theta_c0": to_output(theta_c0, sym)}
    return to_output(x0, sym), geom


def stance_parameters(model: str, geometry: dict[str, Any], k_s: ArrayLike,
                      b_a: ArrayLike = 0.0) -> Any:
    """The stance Function's p vector from touchdown geometry and the gains.

    slip3d: [k_s, r0]; leg_extension: [k_s, b_a, r0, theta_c0];
    long_jump: [k_s, b_a, r1_0, theta_c0]. k_s [N/m], b_a [m/rad].
    """
    if model not in MODELS:
        raise ConfigError(f"model = {model!r}: allowed {', '.join(MODELS)}")
    vals = list(geometry.values()) + [k_s, b_a]
    sym = is_symbolic(*vals)
    if model == "slip3d":
        p = ca.vertcat(to_casadi(k_s), to_casadi(geometry["r0"]))
    elif model == "leg_extension":
        p = ca.vertcat(to_casadi(k_s), to_casadi(b_a), to_casadi(geometry["r0"]),
                       to_casadi(geometry["theta_c0"]))
    else:
        p = ca.vertcat(to_casadi(k_s), to_casadi(b_a), to_casadi(geometry["r1_0"]),
                       to_casadi(geometry["theta_c0"]))
    return to_output(p, sym)


def stance_to_world(model: str, x: ArrayLike, p_f: ArrayLike,
                    params: ModelParams | None = None) -> tuple[Any, Any]:
    """World CoM position [m] and velocity [m/s] of a stance state with its foot at p_f.

    For 'long_jump' this is the combined CoM of m1 and m2 (``params`` required).
    """
    if model not in MODELS:
        raise ConfigError(f"model = {model!r}: allowed {', '.join(MODELS)}")
    sym = is_symbolic(x, p_f)
    xc = to_casadi(x)
    if model == "long_jump":
        from ljump.templates.long_jump import long_jump_kinematics

        kin = long_jump_kinematics(xc, params if params is not None else ModelParams())
        rel, vel = to_casadi(kin["com_position"]), to_casadi(kin["com_velocity"])
    else:
        rel, vel = xc[0:3], xc[3:6]
    return to_output(rel + to_casadi(p_f), sym), to_output(vel, sym)
