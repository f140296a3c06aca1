"""Scenario references: the vertical SLIP orbit, min-jerk blends, soft landing, squat rates."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")

from ljump.errors import ConfigError  # noqa: E402
from ljump.sim.scenarios import GRAVITY, Squat, VerticalSlip, make_scenario, min_jerk, soft_landing_clearance  # noqa: E402


@pytest.fixture()
def orbit() -> VerticalSlip:
    return VerticalSlip(z_td=1.0, flight_height=0.04, omega=20.0)


def test_slip_orbit_is_periodic(orbit) -> None:
    z, dz, _ = orbit.stance(orbit.phi_td)
    assert z == pytest.approx(orbit.z_td) and dz == pytest.approx(-orbit.v_td)
    z, dz, _ = orbit.stance(2 * np.pi - orbit.phi_td)
    assert z == pytest.approx(orbit.z_td) and dz == pytest.approx(orbit.v_td)
    z, dz, ddz = orbit.flight(orbit.flight_time)
    assert z == pytest.approx(orbit.z_td) and dz == pytest.approx(-orbit.v_td) and ddz == -GRAVITY
    assert orbit.flight(orbit.flight_time / 2)[0] == pytest.approx(orbit.apex)
    assert orbit.stance(np.pi)[0] == pytest.approx(orbit.z_bottom)
    assert orbit.stance_time == pytest.approx((2 * np.pi - 2 * orbit.phi_td) / orbit.omega)


def test_slip_stance_obeys_the_spring_law(orbit) -> None:
    for phi in np.linspace(orbit.phi_td, 2 * np.pi - orbit.phi_td, 7):
        z, _, ddz = orbit.stance(phi)
        assert ddz == pytest.approx(orbit.omega**2 * (orbit.z_td - z) - GRAVITY)
        assert orbit.omega**2 * (orbit.z_td - z) >= -1e-12  # the spring only pushes
    assert orbit.peak_force_per_mass == pytest.approx(orbit.omega**2 * (orbit.z_td - orbit.z_bottom))


def test_min_jerk_endpoints_and_rates() -> None:
    a, b = np.array([0.0, 1.0]), np.array([1.0, -1.0])
    p0, v0, acc0 = min_jerk(0.0, 2.0, a, b)
    p1, v1, acc1 = min_jerk(2.0, 2.0, a, b)
    np.testing.assert_allclose(p0, a)
    np.testing.assert_allclose(p1, b)
    assert not v0.any() and not v1.any() and not acc0.any() and not acc1.any()
    h = 1e-6
    pm, vm, _ = min_jerk(0.7 - h, 2.0, a, b)
    pp, vp, _ = min_jerk(0.7 + h, 2.0, a, b)
    _, v, acc = min_jerk(0.7, 2.0, a, b)
    np.testing.assert_allclose((pp - pm) / (2 * h), v, rtol=1e-6)
    np.testing.assert_allclose((vp - vm) / (2 * h), acc, rtol=1e-5)


def test_soft_landing_clearance_lands_slowly() -> None:
    d = 0.02
    assert soft_landing_clearance(0.0, -1.0, -GRAVITY, d) == (0.0, 0.0, 0.0)
    h, dh, _ = soft_landing_clearance(1e-5, -1.0, -GRAVITY, d)
    assert abs(dh) < 2e-3  # ~0 foot speed at touchdown although the CoM falls at 1 m/s
    h, _, _ = soft_landing_clearance(1.0, 0.0, 0.0, d)
    assert h == pytest.approx(1.0 - d, abs=1e-3)
    # chain rule against finite differences along c(t) = c0 + v t + a t²/2
    c0, v, a, eps = 0.015, -0.8, -GRAVITY, 1e-6
    hs = [soft_landing_clearance(c0 + v * t + 0.5 * a * t * t, v + a * t, a, d) for t in (-eps, 0.0, eps)]
    assert (hs[2][0] - hs[0][0]) / (2 * eps) == pytest.approx(hs[1][1], rel=1e-6)
    assert (hs[2][1] - hs[0][1]) / (2 * eps) == pytest.approx(hs[1][2], rel=1e-5)


def test_squat_reference_rates_are_consistent() -> None:
    sc = Squat(amplitude=0.05, frequency=1.0)
    sc.com0 = sc.com_stand = np.array([0.05, 0.0, 1.0])
    h = 1e-6
    for t in (1.3, 2.2, 3.9):
        rp, r0, rm = (sc.reference(t + s, None, {}) for s in (h, 0.0, -h))  # type: ignore[arg-type]
        np.testing.assert_allclose((rp.com - rm.com) / (2 * h), r0.com_velocity, atol=1e-6)
        np.testing.assert_allclose((rp.com_velocity - rm.com_velocity) / (2 * h), r0.com_acceleration, atol=1e-4)
    z = [sc.reference(t, None, {}).com[2] for t in np.linspace(2.0, 3.0, 201)]  # type: ignore[arg-type]
    assert max(z) - 1.0 == pytest.approx(0.05, abs=1e-4) and 1.0 - min(z) == pytest.approx(0.05, abs=1e-4)


def test_unknown_scenario_lists_choices() -> None:
    with pytest.raises(ConfigError, match="bounce"):
        make_scenario("moonwalk")


def test_quintic_decay_boundary_conditions() -> None:
    from ljump.sim.scenarios import quintic_decay

    e, de, dde = quintic_decay(0.0, 0.1, 0.007, 0.09)
    assert (e, de, dde) == pytest.approx((0.007, 0.09, 0.0))
    assert quintic_decay(0.1 - 1e-12, 0.1, 0.007, 0.09) == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert quintic_decay(0.2, 0.1, 0.007, 0.09) == (0.0, 0.0, 0.0)
    h = 1e-6
    mid = [quintic_decay(0.04 + s, 0.1, 0.007, 0.09) for s in (-h, 0.0, h)]
    assert (mid[2][0] - mid[0][0]) / (2 * h) == pytest.approx(mid[1][1], rel=1e-6)
    assert (mid[2][1] - mid[0][1]) / (2 * h) == pytest.approx(mid[1][2], rel=1e-5)
