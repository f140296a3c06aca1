"""Task, state and contact Jacobians against finite differences (Pinocchio sample humanoid)."""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from ljump.control.contacts import FootContact  # noqa: E402
from ljump.control.state import RobotState  # noqa: E402
from ljump.control.tasks import (  # noqa: E402
    CentroidalMomentumTask,
    FramePoseTask,
    OrientationTask,
    PostureTask,
    Task,
)

FEET = ("rleg_effector_body", "lleg_effector_body")
TORSO = "chest2_body"
FRAMES = (*FEET, TORSO)
STEP = 1e-6


@pytest.fixture(scope="module")
def model() -> pin.Model:
    return pin.buildSampleModelHumanoid()


@pytest.fixture(scope="module")
def motion(model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random (q, v, q̈) away from singular or symmetric configurations."""
    rng = np.random.default_rng(7)
    q = pin.randomConfiguration(model, -0.6 * np.ones(model.nq), 0.6 * np.ones(model.nq))
    return q, rng.standard_normal(model.nv), rng.standard_normal(model.nv)


def _state_at(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, t: float) -> RobotState:
    """State after following q̈ = a for time t from (q, v) (second-order exact in t)."""
    qt = pin.integrate(model, q, v * t + 0.5 * a * t * t)
    return RobotState.compute(model, model.createData(), qt, v + a * t, FRAMES)


def _tasks(model: pin.Model) -> list[Task]:
    joints = [model.names[i] for i in range(2, model.njoints)]
    return [
        CentroidalMomentumTask(),
        FramePoseTask(FEET[0]),
        OrientationTask(TORSO),
        PostureTask(model, joints),
    ]


@pytest.mark.parametrize("index", range(4))
def test_task_rate_matches_finite_difference(model, motion, index) -> None:
    """d/dt (J v) = J q̈ + J̇ v: checks the Jacobian and the drift together."""
    q, v, a = motion
    task = _tasks(model)[index]
    s0 = RobotState.compute(model, model.createData(), q, v, FRAMES)
    sp, sm = _state_at(model, q, v, a, STEP), _state_at(model, q, v, a, -STEP)
    rate_fd = (task.compute_jacobian(sp) @ sp.v - task.compute_jacobian(sm) @ sm.v) / (2 * STEP)
    rate = task.compute_jacobian(s0) @ a + task.compute_drift(s0)
    np.testing.assert_allclose(rate, rate_fd, atol=1e-6 * (1 + np.abs(rate_fd).max()))


@pytest.mark.parametrize("index", range(4))
def test_task_error_rate_is_minus_jacobian_velocity(model, motion, index) -> None:
    """ė = -J v for a constant target (angular momentum rows excluded: not integrable)."""
    q, v, _ = motion
    task = _tasks(model)[index]
    s0 = RobotState.compute(model, model.createData(), q, v, FRAMES)
    zero = np.zeros(model.nv)
    # Small constant targets near the current value keep log3 in its linear regime.
    if isinstance(task, CentroidalMomentumTask):
        task.set_target(s0.com + 0.01)
    elif isinstance(task, FramePoseTask):
        task.set_target(s0.frame(task.frame).position, s0.frame(task.frame).rotation)
    elif isinstance(task, OrientationTask):
        task.set_target(s0.frame(task.frame).rotation)
    else:
        task.set_target_from_configuration(s0.q)
    sp, sm = _state_at(model, q, v, zero, STEP), _state_at(model, q, v, zero, -STEP)
    e_rate = (task.compute_error(sp) - task.compute_error(sm)) / (2 * STEP)
    rows = slice(0, 3) if isinstance(task, CentroidalMomentumTask) else slice(None)
    expected = -(task.compute_jacobian(s0) @ v)
    if isinstance(task, CentroidalMomentumTask):
        expected = expected / s0.mass  # linear momentum = m ṗ_com
    np.testing.assert_allclose(e_rate[rows], expected[rows], atol=1e-6)


def test_contact_point_jacobian_matches_finite_difference(model, motion) -> None:
    q, v, _ = motion
    pts = np.array([[0.1, 0.05, -0.02], [0.1, -0.05, -0.02], [-0.05, 0.05, -0.02], [-0.05, -0.05, -0.02]])
    contact = FootContact("right", FEET[0], pts, mu=0.8)
    zero = np.zeros(model.nv)
    s0 = RobotState.compute(model, model.createData(), q, v, FRAMES)
    sp, sm = _state_at(model, q, v, zero, STEP), _state_at(model, q, v, zero, -STEP)
    vel_fd = (contact.point_positions(sp) - contact.point_positions(sm)).ravel() / (2 * STEP)
    np.testing.assert_allclose(contact.force_jacobian(s0) @ v, vel_fd, atol=1e-6)


def test_centroidal_desired_rate_uses_mass_and_gains(model, motion) -> None:
    q, v, _ = motion
    s0 = RobotState.compute(model, model.createData(), q, v, FRAMES)
    task = CentroidalMomentumTask(kp=4.0, kd=0.0, kd_angular=2.0)
    task.set_target(s0.com + np.array([0.0, 0.0, 0.1]), s0.com_velocity)
    des = task.desired_acceleration(s0)
    np.testing.assert_allclose(des[:3], [0.0, 0.0, s0.mass * 4.0 * 0.1], atol=1e-9)
    np.testing.assert_allclose(des[3:], -2.0 * s0.centroidal_momentum[3:], atol=1e-9)


def test_posture_rejects_unknown_joint(model) -> None:
    from ljump.errors import ConfigError

    with pytest.raises(ConfigError, match="nope"):
        PostureTask(model, ["nope"])
