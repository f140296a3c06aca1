"""Long Jump 3D-SLIP (eqs 5-8, Table II): damper smoothing, limits, invariants, references.

Scenario: touchdown after a 6 m/s top of flight with Table IV thrust parameters
(theta 28.8 deg, l_td 0.89 m, k_s 16.5 kN/m, b_a 0.16 m/rad).
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp

from ljump.integrate import StanceSimulation, peak_output, simulate_stance
from ljump.templates.leg_extension import leg_extension_stance
from ljump.templates.long_jump import (
    N_STATE,
    STATE_NAMES,
    STATE_UNITS,
    long_jump_stance,
    smooth_abs_pow,
)
from ljump.templates.params import ModelParams
from ljump.templates.quat import quat_to_rotation
from ljump.templates.touchdown import stance_parameters, tof_to_touchdown, touchdown_state

PARAMS = ModelParams()
THETA, L_TD, K_S, B_A = np.radians(28.8), 0.89, 16.5e3, 0.16
TOF_P, TOF_V = np.array([0.0, 0.0, 0.86]), np.array([6.0, 0.0, 0.0])


def _touchdown(phi: float, p_hip: tuple[float, float, float], vy: float = 0.0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    td = tof_to_touchdown(TOF_P, TOF_V + [0, vy, 0], THETA, phi, L_TD, np.array(p_hip))
    return td["p_c"], td["v_c"], td["p_f"]


def _simulate(params: ModelParams, phi: float = np.radians(-12.3),
              p_hip: tuple[float, float, float] = (0.0, -0.09, 0.0), vy: float = 0.25,
              model: str = "long_jump", m2_vel: str = "com") -> StanceSimulation:
    p_c, v_c, p_f = _touchdown(phi, p_hip, vy)
    x0, geom = touchdown_state(model, p_c, v_c, p_f, params, m2_touchdown_velocity=m2_vel)
    stance = long_jump_stance(params) if model == "long_jump" else leg_extension_stance(params)
    return simulate_stance(stance, x0, stance_parameters(model, geom, K_S, B_A))


@lru_cache(maxsize=None)
def _nominal() -> StanceSimulation:
    return _simulate(PARAMS)


def test_state_metadata_and_function() -> None:
    f = long_jump_stance(PARAMS)
    assert f.name() == "long_jump_stance"
    assert f.name_in() == ["x", "p"]
    assert len(STATE_NAMES) == len(STATE_UNITS) == N_STATE == f.size1_in(0)
    assert f.name_out()[-4:] == ["p1", "p2", "v1", "v2"]


def test_nominal_stance_is_physical() -> None:
    sim = _nominal()
    assert sim.lifted_off and 0.1 < sim.t_liftoff < 0.3
    assert np.min(sim.outputs["spring_force"]) > -1e-6
    assert np.min(sim.outputs["grf"][:, 2]) > -1e-6
    assert sim.outputs["spring_force"][-1] == pytest.approx(0.0, abs=1e-6)
    # The jump converts forward into vertical velocity ("pivot", Fig. 6).
    v_lo = sim.outputs["com_velocity"][-1]
    assert v_lo[0] < 6.0 and v_lo[2] > 2.0


def test_smooth_damper_power() -> None:
    p = np.array([1e-3, 1e-2, -5e-3])
    exact = np.abs(p) ** 2.8
    approx = np.array([float(smooth_abs_pow(ca.DM(v), 2.8, 1e-5)) for v in p])
    np.testing.assert_allclose(approx, exact, rtol=1e-4)
    assert float(smooth_abs_pow(ca.DM(0.0), 2.8, 1e-5)) == 0.0


def test_exact_power_has_nan_hessian_but_model_hessian_is_finite_at_touchdown() -> None:
    s = ca.SX.sym("s")
    # The pitfall: AD of (p^2)^(c/2) gives 0 * inf = NaN at p = 0. (CasADi 3.8 happens to
    # give a finite Hessian for fabs(p)**2.8, but its third derivative is NaN there.)
    naive = ca.Function("h", [s], [ca.hessian((s**2) ** 1.4, s)[0]])
    assert np.isnan(float(naive(0.0)))
    smooth = smooth_abs_pow(s, 2.8, 1e-5)
    d3 = ca.jacobian(ca.jacobian(ca.jacobian(smooth, s), s), s)
    assert np.isfinite(float(ca.Function("d3", [s], [d3])(0.0)))
    p_c, v_c, p_f = _touchdown(np.radians(-12.3), (0.0, -0.09, 0.0), 0.25)
    x0, geom = touchdown_state("long_jump", p_c, v_c, p_f, PARAMS)
    p = stance_parameters("long_jump", geom, K_S, B_A)
    f = long_jump_stance(PARAMS)
    x = ca.SX.sym("x", N_STATE)
    out = f(x=x, p=ca.DM(p))
    obj = ca.sum1(out["xdot"]) + ca.sum1(out["grf"])
    hess = np.array(ca.Function("hf", [x], [ca.hessian(obj, x)[0]])(x0))
    assert np.all(np.isfinite(hess))
    assert np.all(np.isfinite(np.array(ca.Function("jf", [x], [ca.jacobian(out["xdot"], x)])(x0))))


def test_damper_epsilon_change_is_negligible() -> None:
    base = _nominal()
    fine = _simulate(dataclasses.replace(PARAMS, damper_epsilon=PARAMS.damper_epsilon / 10))
    t_b, f_b = peak_output(base, "grf", 2)
    t_f, f_f = peak_output(fine, "grf", 2)
    assert abs(f_b - f_f) / f_f < 1e-3
    assert abs(t_b - t_f) < 1e-5
    assert abs(base.t_liftoff - fine.t_liftoff) / fine.t_liftoff < 1e-3
    for name in ("com_position", "com_velocity"):
        a, b = base.outputs[name][-1], fine.outputs[name][-1]
        assert np.linalg.norm(a - b) / np.linalg.norm(b) < 1e-3


def _com_error(m2: float) -> float:
    params = dataclasses.replace(PARAMS, m1=PARAMS.m - m2, m2=m2, k2=0.0, d2=0.0)
    lj = _simulate(params)
    le = _simulate(PARAMS, model="leg_extension")
    t = np.linspace(0.0, min(lj.t_liftoff, le.t_liftoff), 60)
    a, b = lj.outputs_at(t), le.outputs_at(t)
    err = max(np.max(np.abs(a["com_position"] - b["com_position"])),
              np.max(np.abs(a["com_velocity"] - b["com_velocity"])) * 0.1)
    return max(float(err), abs(lj.t_liftoff - le.t_liftoff) * 6.0)


def test_small_free_leg_mass_approaches_leg_extension() -> None:
    # With k2 = d2 = 0 the tiny m2 falls freely and exerts no force on m1; m1 then obeys the
    # Leg Extension law with m1 = m - m2 instead of m. Differences are O(m2/m) times leg
    # length (~1e-5 m for m2 = 1e-3 kg); the bound 1e-4 m [or 1e-3 m/s in velocity, or
    # 1.7e-5 s in liftoff time] leaves a margin of 10 and shrinks linearly with m2.
    e_small, e_large = _com_error(1e-3), _com_error(1e-1)
    assert e_small < 1e-4
    assert e_large > 20 * e_small  # error really scales with m2 (the check can fail)


def test_momentum_balance_and_quaternion() -> None:
    sim = _nominal()
    t = np.union1d(np.linspace(0.0, 0.03, 6001), np.linspace(0.03, sim.t_liftoff, 4001))
    out = sim.outputs_at(t)
    mom = PARAMS.m1 * out["v1"] + PARAMS.m2 * out["v2"]
    force = out["grf"] + PARAMS.m * np.array(PARAMS.gravity())
    impulse = simpson(force, x=t, axis=0)
    np.testing.assert_allclose(mom[-1] - mom[0], impulse, atol=1e-6 * np.linalg.norm(mom[0]))
    np.testing.assert_allclose(np.linalg.norm(sim.x[:, 2:6], axis=1), 1.0, atol=1e-8)


def test_quaternion_rate_law_along_trajectory() -> None:
    sim = _nominal()
    h = 1e-4
    for t in np.linspace(0.02, sim.t_liftoff - 0.02, 7):
        xm, x0, xp = sim.state_at(np.array([t - h, t, t + h]))
        rot = quat_to_rotation(x0[2:6])
        rdot = (quat_to_rotation(xp[2:6]) - quat_to_rotation(xm[2:6])) / (2 * h)
        s = rdot @ rot.T
        omega = np.array([s[2, 1], s[0, 2], s[1, 0]])
        assert abs(omega[2]) < 1e-4  # soft point contact: no spin about z
        np.testing.assert_allclose(omega[:2], x0[6:8], atol=1e-4)
        assert np.linalg.norm(s + s.T) < 1e-4  # O(h^2 |omega|^3) difference error


def _planar_two_mass(x0_3d: np.ndarray, p: np.ndarray, prm: ModelParams
                     ) -> tuple[float, np.ndarray, float]:
    """Independent sagittal two-mass Long Jump SLIP in Cartesian coordinates.

    m1 at p1 = (x1, z1) slides on a massless leg; the leg (frame r_hat, x2) rotates with m1;
    the leg's normal force on m1 balances the moment of m2's spring-damper about the foot.
    Returns liftoff time, [p1, v1, p2, v2] (x, z pairs) at liftoff and the peak vertical GRF.
    """
    k_s, b_a, r1_0, th0 = p
    r1, r1d, q, wy = x0_3d[0], x0_3d[1], x0_3d[2:6], x0_3d[7]
    r_hat = quat_to_rotation(q)[:, 2][[0, 2]]
    x2 = np.array([r_hat[1], -r_hat[0]])
    p2b = x0_3d[[8, 10]]
    p2bd = x0_3d[[11, 13]]
    s0 = np.r_[r1 * r_hat, r1d * r_hat + r1 * wy * x2,
               prm.r2 * r_hat + p2b[0] * x2 + p2b[1] * r_hat,
               wy * (prm.r2 + p2b[1]) * x2 - wy * p2b[0] * r_hat + p2bd[0] * x2 + p2bd[1] * r_hat]
    grav = np.array([0.0, -prm.g])

    def cross_y(a: np.ndarray, b: np.ndarray) -> float:
        return float(a[1] * b[0] - a[0] * b[1])

    def forces(s: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        p1, v1, p2, v2 = s[0:2], s[2:4], s[4:6], s[6:8]
        r = np.linalg.norm(p1)
        rh = p1 / r
        xh = np.array([rh[1], -rh[0]])
        beta = np.arctan2(p1[0], p1[1])
        bdot = cross_y(p1, v1) / r**2
        rel = p2 - prm.r2 * rh
        a, c = rel @ xh, rel @ rh
        ad = v2 @ xh - prm.r2 * bdot - bdot * c
        cd = v2 @ rh + bdot * a
        fa = -(prm.k2 * a + prm.d2 * ad) * abs(a) ** prm.c2
        fc = -(prm.k2 * c + prm.d2 * cd) * abs(c) ** prm.c2
        f2 = fa * xh + fc * rh
        f_s = k_s * (r1_0 + b_a * (beta - th0) - r)
        normal = -cross_y(p2, f2) / r * xh
        return f_s, f_s * rh + normal, f2

    def rhs(_t: float, s: np.ndarray) -> np.ndarray:
        _, f1, f2 = forces(s)
        return np.r_[s[2:4], f1 / prm.m1 + grav, s[6:8], f2 / prm.m2 + grav]

    def lift(t: float, s: np.ndarray) -> float:
        return forces(s)[0] if t > 1e-3 else 1.0

    lift.terminal, lift.direction = True, -1  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0, 1), s0, method="Radau", rtol=1e-10, atol=1e-12, events=lift,
                    dense_output=True)
    ts = np.linspace(0.0, 0.02, 4001)
    grf = [sum(forces(sol.sol(t))[1:])[1] for t in ts]
    return float(sol.t_events[0][0]), sol.y_events[0][0], float(np.max(grf))


def test_sagittal_stance_is_planar_and_matches_planar_model() -> None:
    sim = _simulate(PARAMS, phi=0.0, p_hip=(0.0, 0.0, 0.0), vy=0.0)
    lateral = sim.x[:, [3, 5, 6, 9, 12]]  # qx, qz, wx, p2y, p2y_dot
    assert np.max(np.abs(lateral)) < 1e-14
    assert np.max(np.abs(sim.outputs["com_position"][:, 1])) < 1e-14
    assert np.max(np.abs(sim.outputs["com_velocity"][:, 1])) < 1e-14
    t_lo, s_lo, grf_peak = _planar_two_mass(sim.x[0], sim.p, PARAMS)
    assert sim.t_liftoff == pytest.approx(t_lo, abs=1e-7)
    mine = np.concatenate([sim.outputs[k][-1][[0, 2]] for k in ("p1", "v1", "p2", "v2")])
    np.testing.assert_allclose(mine[0:4], s_lo[0:4], atol=1e-7)  # p1, v1
    np.testing.assert_allclose(mine[4:8], s_lo[4:8], atol=1e-6)  # p2, v2
    assert peak_output(sim, "grf", 2)[1] == pytest.approx(grf_peak, rel=1e-4)


def _fd_jacobian(fun: ca.Function, x: np.ndarray, h: float = 1e-7) -> np.ndarray:
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((np.array(fun(x + e)) - np.array(fun(x - e))).ravel() / (2 * h))
    return np.column_stack(cols)


def test_jacobian_matches_finite_differences() -> None:
    p_c, v_c, p_f = _touchdown(np.radians(-12.3), (0.0, -0.09, 0.0), 0.25)
    x_td, geom = touchdown_state("long_jump", p_c, v_c, p_f, PARAMS)
    p = stance_parameters("long_jump", geom, K_S, B_A)
    f = long_jump_stance(PARAMS)
    x = ca.SX.sym("x", N_STATE)
    xdot = f(x=x, p=ca.DM(p))["xdot"]
    fx = ca.Function("fx", [x], [xdot])
    jac = ca.Function("jx", [x], [ca.jacobian(xdot, x)])
    rng = np.random.default_rng(3)
    states = [x_td, _nominal().state_at(0.005)]
    for _ in range(4):
        xs = x_td.copy()
        xs[0] += rng.uniform(-0.1, 0.05)
        xs[1] = rng.uniform(-3, 1)
        q = xs[2:6] + rng.normal(scale=0.05, size=4)
        xs[2:6] = q / np.linalg.norm(q)
        xs[6:8] = rng.uniform(-5, 5, 2)
        xs[8:11] = rng.uniform(-0.01, 0.01, 3)
        xs[11:14] = rng.uniform(-3, 3, 3)
        states.append(xs)
    for xs in states:
        j_ad = np.array(jac(xs))
        j_fd = _fd_jacobian(fx, xs)
        scale = np.max(np.abs(j_ad), axis=1, keepdims=True) + 1.0
        assert np.max(np.abs(j_ad - j_fd) / scale) < 1e-5


def test_passive_grf_peak_of_fig2() -> None:
    sim = _nominal()
    t_pk, f_pk = peak_output(sim, "grf", 2)
    late = sim.outputs_at(np.linspace(0.03, sim.t_liftoff, 2000))["grf"][:, 2]
    assert t_pk < 0.02
    assert f_pk > np.max(late)
    assert 5e3 < f_pk < 1.3e4  # DESIGN: 6.6-10 kN at paper-like touchdowns; 6.3 kN here
    # Width at half height of the passive peak (~4-5 ms).
    early_t = np.linspace(0.0, 0.02, 4001)
    early = sim.outputs_at(early_t)["grf"][:, 2]
    above = early_t[early > 0.5 * f_pk]
    assert 1e-3 < above[-1] - above[0] < 1e-2
    # The spring-only vertical force has no such early peak.
    assert peak_output(sim, "spring_grf_z")[0] > 0.03
    # A single point mass (Leg Extension, same total mass) has no passive peak at all.
    ext = _simulate(PARAMS, model="leg_extension")
    e_grf = ext.outputs_at(early_t)["grf"][:, 2]
    assert np.all(np.diff(e_grf) > 0.0)
    assert peak_output(ext, "grf", 2)[0] > 0.03


def test_hessian_of_full_touchdown_chain_is_finite() -> None:
    # The NLP differentiates TOF -> flight -> touchdown map -> stance dynamics twice.
    z = ca.SX.sym("z", 5)  # theta, phi, l_td, k_s, b_a
    td = tof_to_touchdown(ca.DM(TOF_P), ca.DM(TOF_V), z[0], z[1], z[2], ca.DM([0, -0.09, 0]))
    x0, geom = touchdown_state("long_jump", td["p_c"], td["v_c"], td["p_f"], PARAMS)
    p = stance_parameters("long_jump", geom, z[3], z[4])
    out = long_jump_stance(PARAMS)(x=x0, p=p)
    obj = ca.sum1(out["xdot"]) + out["grf"][2]
    hess = ca.Function("hz", [z], [ca.hessian(obj, z)[0]])
    h = np.array(hess([THETA, np.radians(-12.3), L_TD, K_S, B_A]))
    assert np.all(np.isfinite(h)) and np.any(h != 0.0)


def test_registry() -> None:
    from ljump.errors import ConfigError
    from ljump.templates.registry import param_names, state_names, stance_function

    assert stance_function("long_jump", PARAMS).name() == "long_jump_stance"
    assert state_names("slip3d")[0] == "x" and len(state_names("long_jump")) == 14
    assert param_names("leg_extension") == ("k_s", "b_a", "r0", "theta_c0")
    with pytest.raises(ConfigError):
        stance_function("slip2d", PARAMS)
