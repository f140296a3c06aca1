"""3D-SLIP and Leg Extension stance models: energy, equivalence, planar reference, Jacobians."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ljump.integrate import simulate_stance
from ljump.templates.leg_extension import leg_extension_stance
from ljump.templates.params import ModelParams
from ljump.templates.slip3d import STATE_NAMES, STATE_UNITS, slip3d_energy, slip3d_stance
from ljump.templates.touchdown import foot_position, stance_parameters, touchdown_state

PARAMS = ModelParams()
K_S = 16.5e3  # [N/m]


def _running_touchdown(phi: float = np.radians(8.0), vy: float = 0.3) -> tuple[np.ndarray, ...]:
    """A 3D running touchdown at 6 m/s with a lateral component (CoM, velocity, foot)."""
    p_c = np.array([0.0, 0.0, 0.85])
    v_c = np.array([6.0, vy, -0.9])
    p_f = foot_position(p_c, np.radians(25.0), phi, 0.93, [0.0, 0.0, 0.0])
    return p_c, v_c, p_f


def test_state_metadata() -> None:
    assert len(STATE_NAMES) == len(STATE_UNITS) == slip3d_stance(PARAMS).size1_in(0)


def test_slip3d_conserves_energy_over_stance() -> None:
    p_c, v_c, p_f = _running_touchdown()
    x0, geom = touchdown_state("slip3d", p_c, v_c, p_f, PARAMS)
    p = stance_parameters("slip3d", geom, K_S)
    sim = simulate_stance(slip3d_stance(PARAMS), x0, p)
    assert sim.lifted_off and 0.05 < sim.t_liftoff < 0.5
    energies = np.array([slip3d_energy(x, p, PARAMS) for x in sim.x])
    e0 = energies[0]
    assert np.max(np.abs(energies - e0)) / abs(e0) < 1e-8
    # Liftoff: the spring is back at rest length.
    assert np.linalg.norm(sim.x_liftoff[0:3]) == pytest.approx(float(geom["r0"]), abs=1e-9)


def test_leg_extension_with_zero_gain_equals_slip3d() -> None:
    p_c, v_c, p_f = _running_touchdown()
    x0, geom = touchdown_state("slip3d", p_c, v_c, p_f, PARAMS)
    x0e, geome = touchdown_state("leg_extension", p_c, v_c, p_f, PARAMS)
    np.testing.assert_allclose(x0, x0e)
    sim = simulate_stance(slip3d_stance(PARAMS), x0, stance_parameters("slip3d", geom, K_S))
    sime = simulate_stance(leg_extension_stance(PARAMS), x0e,
                           stance_parameters("leg_extension", geome, K_S, 0.0))
    assert sime.t_liftoff == pytest.approx(sim.t_liftoff, abs=1e-9)
    ts = np.linspace(0.0, sim.t_liftoff, 50)
    np.testing.assert_allclose(sime.state_at(ts), sim.state_at(ts), atol=1e-8)
    # ... and a non-zero gain really changes the motion (the comparison can fail).
    simb = simulate_stance(leg_extension_stance(PARAMS), x0e,
                           stance_parameters("leg_extension", geome, K_S, 0.16))
    assert np.max(np.abs(simb.x_liftoff - sim.x_liftoff)) > 1e-2


def _planar_polar_slip(x0: np.ndarray, k_s: float, r0: float, b_a: float, th0: float,
                       m: float, g: float) -> tuple[float, np.ndarray]:
    """Independent planar (x, z) SLIP in polar coordinates (r, th from vertical)."""
    def rhs(_t: float, s: np.ndarray) -> np.ndarray:
        r, th, rd, thd = s
        f = k_s * (r0 + b_a * (th - th0) - r)
        return np.array([rd, thd, r * thd**2 - g * np.cos(th) + f / m,
                         (-2 * rd * thd + g * np.sin(th)) / r])

    def lift(_t: float, s: np.ndarray) -> float:
        return k_s * (r0 + b_a * (s[1] - th0) - s[0]) if _t > 1e-4 else 1.0

    lift.terminal, lift.direction = True, -1  # type: ignore[attr-defined]
    x, z, vx, vz = x0[0], x0[2], x0[3], x0[5]
    r = np.hypot(x, z)
    th = np.arctan2(x, z)
    rd = (x * vx + z * vz) / r
    thd = (z * vx - x * vz) / r**2
    sol = solve_ivp(rhs, (0, 1), [r, th, rd, thd], events=lift, rtol=1e-11, atol=1e-12,
                    method="DOP853")
    r, th, rd, thd = sol.y_events[0][0]
    state = np.array([r * np.sin(th), r * np.cos(th), rd * np.sin(th) + r * thd * np.cos(th),
                      rd * np.cos(th) - r * thd * np.sin(th)])
    return float(sol.t_events[0][0]), state


@pytest.mark.parametrize("model,b_a", [("slip3d", 0.0), ("leg_extension", 0.16)])
def test_sagittal_stance_is_planar_and_matches_polar_model(model: str, b_a: float) -> None:
    p_c = np.array([0.0, 0.0, 0.85])
    v_c = np.array([6.0, 0.0, -0.9])
    p_f = foot_position(p_c, np.radians(27.0), 0.0, 0.9, [0.0, 0.0, 0.0])
    x0, geom = touchdown_state(model, p_c, v_c, p_f, PARAMS)
    stance = slip3d_stance(PARAMS) if model == "slip3d" else leg_extension_stance(PARAMS)
    sim = simulate_stance(stance, x0, stance_parameters(model, geom, K_S, b_a))
    assert np.max(np.abs(sim.x[:, [1, 4]])) == 0.0
    t_lo, ref = _planar_polar_slip(x0, K_S, float(np.linalg.norm(x0[:3])), b_a,
                                   float(np.arctan2(x0[0], x0[2])), PARAMS.m, PARAMS.g)
    assert sim.t_liftoff == pytest.approx(t_lo, abs=1e-8)
    np.testing.assert_allclose(sim.x_liftoff[[0, 2, 3, 5]], ref, atol=1e-7)


def _fd_jacobian(fun: ca.Function, x: np.ndarray, p: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((np.array(fun(x + e, p)) - np.array(fun(x - e, p))).ravel() / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("maker,p", [(slip3d_stance, [K_S, 0.95]),
                                     (leg_extension_stance, [K_S, 0.16, 0.95, -0.4])])
def test_jacobian_matches_finite_differences(maker, p) -> None:  # type: ignore[no-untyped-def]
    stance = maker(PARAMS)
    x = ca.SX.sym("x", 6)
    xdot = stance(x=x, p=ca.DM(p))["xdot"]
    f = ca.Function("f", [x, ca.SX.sym("q", 0)], [xdot])
    jac = ca.Function("j", [x], [ca.jacobian(xdot, x)])
    rng = np.random.default_rng(0)
    for _ in range(5):
        xs = np.concatenate([rng.uniform([-0.4, -0.2, 0.7], [0.4, 0.2, 0.95]),
                             rng.uniform(-3, 6, 3)])
        fd = _fd_jacobian(f, xs, np.zeros(0))
        np.testing.assert_allclose(np.array(jac(xs)), fd, rtol=1e-6, atol=1e-3)
