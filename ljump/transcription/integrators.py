"""Fixed-step explicit integrators as SX ``ca.Function`` s ``(x, p, h) -> x(h)``.

These are the per-interval functions of multiple shooting: SX so that their derivatives are
cheap, mapped over the intervals by the transcription.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca

from ljump.errors import ConfigError
from ljump.transcription.phase import call_dynamics, sx_dynamics

INTEGRATORS = ("rk4", "rk2", "euler")


def _rk4(f: Callable[[ca.SX], ca.SX], x: ca.SX, h: ca.SX) -> ca.SX:
    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def _rk2(f: Callable[[ca.SX], ca.SX], x: ca.SX, h: ca.SX) -> ca.SX:
    return x + h * f(x + 0.5 * h * f(x))


def _euler(f: Callable[[ca.SX], ca.SX], x: ca.SX, h: ca.SX) -> ca.SX:
    return x + h * f(x)


_STEPS = {"rk4": _rk4, "rk2": _rk2, "euler": _euler}


def step_function(dynamics: ca.Function, method: str = "rk4", substeps: int = 1) -> ca.Function:
    """``F(x, p, h)``: ``substeps`` equal explicit steps of ``method`` over a length ``h`` [s].

    Built in SX (MX dynamics are expanded when possible).
    """
    if method not in _STEPS:
        raise ConfigError(f"integrator '{method}' not allowed; use one of {INTEGRATORS}")
    if substeps < 1:
        raise ConfigError(f"substeps must be >= 1, got {substeps}")
    dyn = sx_dynamics(dynamics)
    sym = ca.SX if dyn.is_a("SXFunction") else ca.MX
    nx = dyn.size1_in(0)
    n_p = dyn.numel_in(1) if dyn.n_in() > 1 else 0
    x = sym.sym("x", nx)
    p = sym.sym("p", n_p)
    h = sym.sym("h")

    def f(state: ca.SX) -> ca.SX:
        return call_dynamics(dyn, state, p)[0]

    step = _STEPS[method]
    xk = x
    dt = h / substeps
    for _ in range(substeps):
        xk = step(f, xk, dt)
    return ca.Function(
        f"{dynamics.name()}_{method}x{substeps}", [x, p, h], [xk], ["x", "p", "h"], ["xf"]
    )
