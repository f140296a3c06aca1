"""Quaternion helpers, scalar-first ``[w, x, y, z]``, CasADi SX/MX-generic.

All functions accept CasADi expressions (returning the same kind) or numbers (returning
NumPy arrays). Angular velocities are *inertial*: for R(t) with dR/dt = S(omega) R the
quaternion rate is ``q' = 1/2 [0, omega] (x) q``.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ljump.templates._backend import ArrayLike, is_symbolic, to_casadi, to_output


def skew(v: ArrayLike) -> Any:
    """Cross-product matrix S(v) with S(v) b = v x b (3x3)."""
    sym = is_symbolic(v)
    v = to_casadi(v)
    s = ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )
    return to_output(s, sym)


def quat_multiply(a: ArrayLike, b: ArrayLike) -> Any:
    """Hamilton product a (x) b of two [w, x, y, z] quaternions (4-vector)."""
    sym = is_symbolic(a, b)
    a = to_casadi(a)
    b = to_casadi(b)
    aw, av = a[0], a[1:4]
    bw, bv = b[0], b[1:4]
    w = aw * bw - ca.dot(av, bv)
    v = aw * bv + bw * av + ca.cross(av, bv)
    return to_output(ca.vertcat(w, v), sym)


def quat_conjugate(q: ArrayLike) -> Any:
    """Conjugate [w, -x, -y, -z] (the inverse for a unit quaternion)."""
    sym = is_symbolic(q)
    q = to_casadi(q)
    return to_output(ca.vertcat(q[0], -q[1:4]), sym)


def quat_to_rotation(q: ArrayLike) -> Any:
    """Rotation matrix (3x3) of the quaternion q = [w, x, y, z].

    The formula divides by |q|^2, i.e. it is the rotation of q/|q|: R stays exactly
    orthonormal even when an integrator lets |q| drift slightly from 1.
    """
    sym = is_symbolic(q)
    q = to_casadi(q)
    w, v = q[0], q[1:4]
    n = ca.dot(q, q)
    s = to_casadi(skew(v))
    r = ca.DM.eye(3) + (2.0 / n) * (w * s + ca.mtimes(s, s))
    return to_output(r, sym)


def quat_rate(q: ArrayLike, omega_inertial: ArrayLike) -> Any:
    """Quaternion time derivative q' = 1/2 [0, omega] (x) q for inertial omega [rad/s]."""
    sym = is_symbolic(q, omega_inertial)
    omega = to_casadi(omega_inertial)
    qc = to_casadi(q)
    rate = 0.5 * to_casadi(quat_multiply(ca.vertcat(0, omega), qc))
    return to_output(rate, sym)


def rotation_to_quat(rot: ArrayLike) -> np.ndarray:
    """Unit quaternion [w, x, y, z] with w >= 0 of a numeric rotation matrix (Shepperd)."""
    r = np.asarray(ca.DM(rot) if isinstance(rot, ca.DM) else rot, dtype=float)
    tr = float(np.trace(r))
    # Pick the largest of 4 candidate pivots for numerical robustness.
    cands = [tr, r[0, 0], r[1, 1], r[2, 2]]
    i = int(np.argmax(cands))
    if i == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif i == 1:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif i == 2:
        s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    qa = np.array(q)
    qa /= np.linalg.norm(qa)
    return qa if qa[0] >= 0.0 else -qa


def omega_from_quat_rate(q: ArrayLike, qdot: ArrayLike) -> Any:
    """Inertial angular velocity implied by (q, q'): [0, omega] = 2 q' (x) conj(q) / |q|^2."""
    sym = is_symbolic(q, qdot)
    qc = to_casadi(q)
    prod = to_casadi(quat_multiply(to_casadi(qdot), to_casadi(quat_conjugate(qc))))
    return to_output(2.0 * prod[1:4] / ca.dot(qc, qc), sym)
