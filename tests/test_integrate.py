"""Adaptive stance re-simulation: liftoff event, accuracy against a closed form, peak search."""

from __future__ import annotations

import numpy as np
import pytest

from ljump.errors import SimulationError
from ljump.integrate import peak_output, simulate_stance
from ljump.templates.params import ModelParams
from ljump.templates.slip3d import slip3d_stance

PARAMS = ModelParams()
K_S, R0, V0 = 20e3, 0.9, 1.2  # stiffness [N/m], rest length [m], touchdown sink speed [m/s]


def _vertical_bounce_closed_form() -> tuple[float, float, float]:
    """(t_liftoff, t_bottom, peak spring force) of a vertical SLIP hop, closed form."""
    w = np.sqrt(K_S / PARAMS.m)
    u0 = PARAMS.g / w**2
    amp = np.hypot(u0, V0 / w)
    phase = np.arctan2(V0 / w, u0)
    t_bottom = (np.pi - phase) / w
    return 2 * t_bottom, t_bottom, K_S * (u0 + amp)


@pytest.mark.parametrize("method", ["Radau", "BDF", "DOP853"])
def test_vertical_hop_matches_closed_form(method: str) -> None:
    sim = simulate_stance(slip3d_stance(PARAMS), [0, 0, R0, 0, 0, -V0], [K_S, R0],
                          method=method)
    t_lo, t_bot, f_max = _vertical_bounce_closed_form()
    tol = 1e-7 if method != "BDF" else 1e-5  # BDF is low order
    assert sim.lifted_off
    assert sim.t_liftoff == pytest.approx(t_lo, abs=tol)
    assert sim.x_liftoff[5] == pytest.approx(V0, abs=tol * 100)  # elastic rebound
    t_pk, f_pk = peak_output(sim, "spring_force")
    assert t_pk == pytest.approx(t_bot, abs=1e-5)
    assert f_pk == pytest.approx(f_max, rel=1e-7)
    assert sim.n_steps > 0 and sim.n_rhs >= sim.n_steps
    assert sim.t[0] == 0.0 and sim.t[-1] == pytest.approx(sim.t_liftoff)
    assert sim.outputs["spring_force"].shape == sim.t.shape
    assert sim.outputs["grf"].shape == (sim.t.size, 3)


def test_trivial_root_at_touchdown_is_skipped_and_extension_lifts_off_at_once() -> None:
    stance = slip3d_stance(PARAMS)
    # f_s = 0 at t = 0 must not count as liftoff ...
    sim = simulate_stance(stance, [0, 0, R0, 0, 0, -V0], [K_S, R0])
    assert sim.t_liftoff > 0.1
    # ... but a leg that extends from touchdown (moving away from the foot) lifts off at once.
    up = simulate_stance(stance, [0, 0, R0, 0, 0, +V0], [K_S, R0])
    assert up.lifted_off and up.t_liftoff < 1e-6


def test_no_liftoff_mode_and_sparse_output() -> None:
    stance = slip3d_stance(PARAMS)
    sim = simulate_stance(stance, [0, 0, R0, 0, 0, -V0], [K_S, R0], t_max=0.05, liftoff=False,
                          dense=False)
    assert not sim.lifted_off and sim.t[-1] == pytest.approx(0.05)
    with pytest.raises(SimulationError):
        sim.state_at(0.01)
    # Peak without a dense solution falls back to the step grid (still near the true value).
    _, f_pk = peak_output(sim, "spring_force")
    assert f_pk == pytest.approx(float(sim.outputs["spring_force"].max()))
    # Not lifted off within t_max: reported as such, not as an error.
    short = simulate_stance(stance, [0, 0, R0, 0, 0, -V0], [K_S, R0], t_max=0.05)
    assert short.t_liftoff is None and short.x_liftoff is None


def test_dense_state_matches_steps() -> None:
    sim = simulate_stance(slip3d_stance(PARAMS), [0, 0, R0, 0.5, 0, -V0], [K_S, R0])
    np.testing.assert_allclose(sim.state_at(sim.t[1:-1]), sim.x[1:-1], atol=1e-10)
    np.testing.assert_allclose(sim.state_at(sim.t_liftoff), sim.x_liftoff, atol=1e-10)


def test_mx_stance_function_is_accepted() -> None:
    import casadi as ca

    sx = slip3d_stance(PARAMS)
    x, p = ca.MX.sym("x", 6), ca.MX.sym("p", 2)
    mx = ca.Function("mx_stance", [x, p], sx.call([x, p]), ["x", "p"], sx.name_out())
    a = simulate_stance(sx, [0, 0, R0, 0, 0, -V0], [K_S, R0])
    b = simulate_stance(mx, [0, 0, R0, 0, 0, -V0], [K_S, R0])
    assert b.t_liftoff == pytest.approx(a.t_liftoff, abs=1e-12)


def test_stance_jacobian_matches_finite_differences() -> None:
    """stance_jacobian is d xdot/dx of the stance with its parameters frozen (central
    differences of the stance's own xdot agree to 1e-6 relative)."""
    import casadi as ca

    from ljump.integrate import stance_jacobian

    stance = slip3d_stance(PARAMS)
    p = np.array([K_S, R0])
    x = np.array([0.05, 0.01, 0.85, 5.5, 0.1, -0.4])

    def xdot(y: np.ndarray) -> np.ndarray:
        return np.array(stance(x=ca.DM(y), p=ca.DM(p))["xdot"], dtype=float).reshape(-1)

    h = 1e-6
    numeric = np.column_stack([(xdot(x + h * e) - xdot(x - h * e)) / (2 * h) for e in np.eye(x.size)])
    exact = stance_jacobian(stance, p)(x)
    assert exact.shape == (6, 6)
    np.testing.assert_allclose(exact, numeric, rtol=1e-6, atol=1e-6 * np.abs(numeric).max())
