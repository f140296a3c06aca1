"""Apex-to-apex return map: fixed point at the gait, exact Jacobian vs finite differences."""

from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np
import pytest

from ljump.gait.running import Gait, solve_gait
from ljump.gait.settings import GaitSettings
from ljump.gait.step_map import return_map_jacobian
from ljump.gait.verify import simulate_step
from ljump.templates.params import ModelParams

PARAMS = ModelParams()
SETTINGS = GaitSettings()
# Central-difference steps per input: z, vx, vy [m, m/s]; theta, phi [rad], l_td [m], k_s [N/m]
STEPS = np.array([1e-4, 1e-4, 1e-4, 1e-5, 1e-5, 1e-5, 1e-1])


@pytest.fixture(scope="module")
def gait() -> Gait:
    return solve_gait(6.0, SETTINGS, PARAMS)


@pytest.fixture(scope="module")
def rmap(gait: Gait) -> ca.Function:
    return gait.return_map(SETTINGS, PARAMS)


@pytest.fixture(scope="module")
def jacobian(gait: Gait, rmap: ca.Function) -> np.ndarray:
    out = return_map_jacobian(rmap)(tof=gait.tof_state, u=gait.controls)
    return np.hstack([np.asarray(out["d_tof"]), np.asarray(out["d_u"])])


def _central_difference(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], x: np.ndarray,
                        u: np.ndarray) -> np.ndarray:
    z = np.concatenate([x, u])
    cols = []
    for i, h in enumerate(STEPS):
        dz = np.zeros(7)
        dz[i] = h
        plus, minus = z + dz, z - dz
        cols.append((fun(plus[:3], plus[3:]) - fun(minus[:3], minus[3:])) / (2 * h))
    return np.column_stack(cols)


def test_fixed_point_of_the_mirrored_map_is_the_gait_tof(gait: Gait, rmap: ca.Function) -> None:
    out = rmap(tof=gait.tof_state, u=gait.controls)
    # same RK4 discretization as the NLP; the gait itself was polished on the Radau map
    np.testing.assert_allclose(np.asarray(out["tof_next_mirrored"]).ravel(), gait.tof_state,
                               atol=1e-7)
    assert float(out["stance_time"]) == pytest.approx(gait.stance_time, abs=1e-7)
    assert float(out["step_length"]) == pytest.approx(gait.step_length, abs=1e-6)
    foot = np.asarray(out["foot_offset"]).ravel() + np.asarray(gait.tof_position)
    np.testing.assert_allclose(foot, gait.foot_position, atol=1e-7)
    # off the fixed point the map moves the state (the check above can fail)
    shifted = gait.tof_state + np.array([0.0, 0.0, 0.02])
    off = np.asarray(rmap(tof=shifted, u=gait.controls)["tof_next_mirrored"]).ravel()
    assert np.max(np.abs(off - shifted)) > 1e-3


def test_jacobian_matches_finite_differences_of_the_map(gait: Gait, rmap: ca.Function,
                                                        jacobian: np.ndarray) -> None:
    def fun(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.asarray(rmap(tof=x, u=u)["tof_next"]).ravel()

    fd = _central_difference(fun, gait.tof_state, gait.controls)
    scale = np.max(np.abs(jacobian), axis=0)
    assert np.all(np.max(np.abs(fd - jacobian), axis=0) <= 1e-6 * scale)


def test_jacobian_matches_finite_differences_of_the_adaptive_step(gait: Gait,
                                                               jacobian: np.ndarray) -> None:
    def fun(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        step = simulate_step(np.array([0.0, 0.0, x[0]]), np.array([x[1], x[2], 0.0]), u,
                             np.array(gait.p_hip), PARAMS)
        return np.array([step.next_tof_position[2], step.next_tof_velocity[0],
                         step.next_tof_velocity[1]])

    fd = _central_difference(fun, gait.tof_state, gait.controls)
    scale = np.max(np.abs(jacobian), axis=0)
    assert np.all(np.max(np.abs(fd - jacobian), axis=0) <= 1e-5 * scale)


def test_energy_conservation_gives_a_unit_eigenvalue(jacobian: np.ndarray) -> None:
    """The SLIP step conserves energy, so d(mirrored map)/d(tof) has an eigenvalue 1; the
    lateral mode of the uncontrolled 3D-SLIP is unstable (|eigenvalue| > 1)."""
    eig = np.linalg.eigvals(np.diag([1.0, 1.0, -1.0]) @ jacobian[:, :3])
    assert np.min(np.abs(eig - 1.0)) < 1e-6
    assert np.max(np.abs(eig)) > 1.0


def test_dead_beat_foot_placement_restores_height_and_lateral_velocity(gait: Gait) -> None:
    from ljump.gait.feedback import foot_placement_gain

    gain = foot_placement_gain(gait, SETTINGS, PARAMS)
    assert gain.shape == (2, 3)
    err = np.array([0.01, 0.0, 0.03])  # TOF 1 cm high and 3 cm/s lateral velocity error

    def next_error(du: np.ndarray) -> np.ndarray:
        x = gait.tof_state + err
        u = gait.controls + np.concatenate([du, [0.0, 0.0]])
        step = simulate_step(np.array([0.0, 0.0, x[0]]), np.array([x[1], x[2], 0.0]), u,
                             np.array(gait.p_hip), PARAMS)
        nxt = np.array([step.next_tof_position[2], step.next_tof_velocity[1]])
        return nxt - np.array([gait.tof_state[0], -gait.tof_state[2]])

    open_loop = np.abs(next_error(np.zeros(2)))
    closed = np.abs(next_error(gain @ err))
    assert np.all(closed < 0.1 * open_loop)  # only the second-order remainder is left
