"""Closed-form flight, quaternion helpers, eq. (12) foot placement and the touchdown maps."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ljump.errors import ConfigError, InfeasibleError
from ljump.templates.flight import apex, flight_state, time_to_height
from ljump.templates.long_jump import long_jump_kinematics, long_jump_momentum
from ljump.templates.params import ModelParams
from ljump.templates.quat import (
    omega_from_quat_rate,
    quat_multiply,
    quat_rate,
    quat_to_rotation,
    rotation_to_quat,
    skew,
)
from ljump.templates.touchdown import (
    foot_position,
    leg_quaternion,
    stance_to_world,
    tof_to_touchdown,
    touchdown_height,
    touchdown_state,
)

PARAMS = ModelParams()
P_HIP = np.array([0.0, -0.09, 0.0])


def test_flight_matches_numerical_integration() -> None:
    p0, v0 = np.array([0.3, -0.1, 1.0]), np.array([6.0, 0.2, 1.5])
    sol = solve_ivp(lambda _t, s: np.r_[s[3:], 0, 0, -9.81], (0, 0.4), np.r_[p0, v0],
                    rtol=1e-12, atol=1e-12)
    p, v = flight_state(p0, v0, 0.4)
    np.testing.assert_allclose(np.r_[p, v], sol.y[:, -1], atol=1e-9)


def test_time_to_height_branches_and_apex() -> None:
    p0z, v0z = 1.0, 1.5
    t_up = time_to_height(p0z, v0z, 1.1, descending=False)
    t_down = time_to_height(p0z, v0z, 1.1, descending=True)
    assert 0 < t_up < v0z / 9.81 < t_down
    for t in (t_up, t_down):
        assert flight_state([0, 0, p0z], [0, 0, v0z], t)[0][2] == pytest.approx(1.1, abs=1e-12)
    t_a, p_a, v_a = apex([0, 0, p0z], [1.0, 0, v0z])
    assert v_a[2] == pytest.approx(0.0, abs=1e-12)
    assert p_a[2] == pytest.approx(p0z + v0z**2 / (2 * 9.81))
    assert t_a == pytest.approx(0.5 * (t_up + t_down))
    with pytest.raises(InfeasibleError):
        time_to_height(p0z, v0z, 2.0)


def test_flight_is_symbolic() -> None:
    p0, v0, t = ca.SX.sym("p0", 3), ca.SX.sym("v0", 3), ca.SX.sym("t")
    p, v = flight_state(p0, v0, t)
    assert isinstance(p, ca.SX)
    th = ca.Function("th", [p0, v0], [time_to_height(p0[2], v0[2], 0.8)])
    assert float(th([0, 0, 1.0], [6, 0, 0])) == pytest.approx(time_to_height(1.0, 0.0, 0.8))


def test_quaternion_helpers() -> None:
    rng = np.random.default_rng(1)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    rot = quat_to_rotation(q)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation_to_quat(rot), q * np.sign(q[0]), atol=1e-12)
    # Composition: R(a (x) b) = R(a) R(b); R(2q) = R(q) (normalising formula).
    b = rng.normal(size=4)
    np.testing.assert_allclose(quat_to_rotation(quat_multiply(q, b)),
                               rot @ quat_to_rotation(b), atol=1e-12)
    np.testing.assert_allclose(quat_to_rotation(2 * q), rot, atol=1e-14)
    v = rng.normal(size=3)
    np.testing.assert_allclose(skew(v) @ [1.0, 2.0, 3.0], np.cross(v, [1.0, 2.0, 3.0]))
    # Inertial rate law: R(q + h q') ~ (I + h S(omega)) R(q).
    omega = np.array([0.7, -1.3, 0.0])
    h = 1e-6
    qd = quat_rate(q, omega)
    rdot = (quat_to_rotation(q + h * qd) - quat_to_rotation(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(rdot, skew(omega) @ rot, atol=1e-8)
    np.testing.assert_allclose(omega_from_quat_rate(q, qd), omega, atol=1e-12)


def test_foot_position_and_touchdown_height() -> None:
    theta, phi, l_td = np.radians(28.8), np.radians(-12.3), 0.89
    h = touchdown_height(theta, l_td, P_HIP)
    p_f = foot_position([1.0, 0.2, h], theta, phi, l_td, P_HIP)
    assert p_f[2] == pytest.approx(0.0, abs=1e-15)
    assert np.linalg.norm(p_f - [1.0, 0.2, h] - P_HIP) == pytest.approx(l_td)
    assert p_f[0] > 1.0  # theta > 0 puts the foot ahead of the CoM
    assert p_f[1] - 0.2 - P_HIP[1] > 0  # phi < 0 moves the foot to +y, as eq. (12) reads


def test_tof_to_touchdown_closed_form() -> None:
    td = tof_to_touchdown([0, 0, 1.0], [6, 0, 0], np.radians(28.8), np.radians(-12.3), 0.89,
                          P_HIP)
    assert td["p_f"][2] == pytest.approx(0.0, abs=1e-12)
    assert td["v_c"][2] == pytest.approx(-9.81 * td["t_flight"])
    assert td["p_c"][0] == pytest.approx(6 * td["t_flight"])
    # Symbolic version agrees.
    th = ca.SX.sym("th")
    tds = tof_to_touchdown(ca.DM([0, 0, 1.0]), ca.DM([6, 0, 0]), th, np.radians(-12.3), 0.89,
                           ca.DM(P_HIP))
    f = ca.Function("f", [th], [tds["p_f"], tds["t_flight"]])
    pf, t = f(np.radians(28.8))
    np.testing.assert_allclose(np.array(pf).ravel(), td["p_f"], atol=1e-12)


def _touchdown() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    td = tof_to_touchdown([0, 0, 1.0], [6, 0.3, 0], np.radians(28.8), np.radians(-12.3), 0.89,
                          P_HIP)
    return td["p_c"], td["v_c"], td["p_f"]


@pytest.mark.parametrize("twist", ["min_rotation", "pitch_roll"])
@pytest.mark.parametrize("m2_vel", ["com", "leg"])
def test_long_jump_touchdown_map(twist: str, m2_vel: str) -> None:
    p_c, v_c, p_f = _touchdown()
    x0, geom = touchdown_state("long_jump", p_c, v_c, p_f, PARAMS, twist, m2_vel)
    assert x0.shape == (14,)
    np.testing.assert_allclose(x0[8:11], 0.0)  # m2 on its rest point
    assert np.linalg.norm(x0[2:6]) == pytest.approx(1.0, abs=1e-14)
    kin = long_jump_kinematics(x0, PARAMS)
    np.testing.assert_allclose(kin["com_position"] + p_f, p_c, atol=1e-12)
    np.testing.assert_allclose(long_jump_momentum(x0, PARAMS), PARAMS.m * v_c, atol=1e-10)
    np.testing.assert_allclose(kin["r_hat"], (p_c - p_f) / np.linalg.norm(p_c - p_f), atol=1e-14)
    assert geom["r1_0"] == pytest.approx(x0[0])
    pw, vw = stance_to_world("long_jump", x0, p_f, PARAMS)
    np.testing.assert_allclose(pw, p_c, atol=1e-12)
    np.testing.assert_allclose(vw, v_c, atol=1e-12)
    if m2_vel == "com":
        np.testing.assert_allclose(kin["v1"], v_c, atol=1e-12)
        np.testing.assert_allclose(kin["v2"], v_c, atol=1e-12)
    else:
        np.testing.assert_allclose(x0[11:14], 0.0)
        assert np.linalg.norm(kin["v1"] - v_c) > 0.1  # m1 then moves faster than the CoM
    rot = kin["R"]
    if twist == "pitch_roll":
        assert rot[1, 0] == pytest.approx(0.0, abs=1e-14)  # x2 in the sagittal plane
    else:
        assert x0[5] == pytest.approx(0.0, abs=1e-14)  # rotation axis horizontal (z x r_hat)


def test_twists_agree_for_a_sagittal_leg() -> None:
    r_hat = np.array([-np.sin(0.4), 0.0, np.cos(0.4)])
    np.testing.assert_allclose(leg_quaternion(r_hat, "min_rotation"),
                               leg_quaternion(r_hat, "pitch_roll"), atol=1e-14)
    with pytest.raises(ConfigError):
        leg_quaternion(r_hat, "yaw")


def test_touchdown_state_symbolic_matches_numeric() -> None:
    p_c, v_c, p_f = _touchdown()
    pc, vc = ca.MX.sym("pc", 3), ca.MX.sym("vc", 3)
    xs, gs = touchdown_state("long_jump", pc, vc, ca.DM(p_f), PARAMS)
    f = ca.Function("f", [pc, vc], [xs, gs["r1_0"], gs["theta_c0"]])
    x_num, g_num = touchdown_state("long_jump", p_c, v_c, p_f, PARAMS)
    xs_val, r1, th = f(p_c, v_c)
    np.testing.assert_allclose(np.array(xs_val).ravel(), x_num, atol=1e-12)
    assert float(th) == pytest.approx(g_num["theta_c0"])
    with pytest.raises(ConfigError):
        touchdown_state("slip2d", p_c, v_c, p_f, PARAMS)


def test_point_mass_touchdown_and_world_map() -> None:
    p_c, v_c, p_f = _touchdown()
    x0, geom = touchdown_state("leg_extension", p_c, v_c, p_f, PARAMS)
    np.testing.assert_allclose(x0, np.r_[p_c - p_f, v_c])
    assert geom["r0"] == pytest.approx(0.89 * 1.0, rel=0.02)  # ~ l_td (small hip offset)
    assert geom["theta_c0"] < 0  # CoM behind the foot at touchdown
    pw, vw = stance_to_world("slip3d", x0, p_f)
    np.testing.assert_allclose(pw, p_c)
