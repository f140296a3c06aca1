"""The toe-line contact (heel raised) and the controller's switch onto it."""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
pytest.importorskip("proxsuite")

from ljump.control.contacts import FootContact, ToeContact  # noqa: E402
from ljump.control.state import RobotState  # noqa: E402

FOOT = "rleg_effector_body"
# Sole corners [m]: two toes at x = 0.1, two heels at x = -0.05.
POINTS = np.array([[0.1, 0.05, 0.0], [0.1, -0.05, 0.0], [-0.05, 0.05, 0.0], [-0.05, -0.05, 0.0]])


@pytest.fixture(scope="module")
def model() -> pin.Model:
    return pin.buildSampleModelHumanoid()


def _random_motion(model: pin.Model, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = pin.randomConfiguration(model, -0.5 * np.ones(model.nq), 0.5 * np.ones(model.nq))
    return q, rng.standard_normal(model.nv), rng.standard_normal(model.nv)


def _state(model: pin.Model, q: np.ndarray, v: np.ndarray) -> RobotState:
    return RobotState.compute(model, model.createData(), q, v, (FOOT,))


def test_toe_contact_keeps_the_toe_points_and_the_contact_settings() -> None:
    flat = FootContact("right", FOOT, POINTS, mu=0.8, min_normal_force=5.0, motion_damping=7.0)
    toe = ToeContact.from_flat(flat)
    assert toe.n_points == 2 and toe.n_forces == 6
    np.testing.assert_allclose(toe.points, POINTS[:2])
    assert (toe.name, toe.frame, toe.mu, toe.min_normal_force, toe.motion_damping) == ("right", FOOT, 0.8, 5.0, 7.0)


def test_toe_rows_free_exactly_the_pitch_about_the_toe_line(model) -> None:
    q, v, _ = _random_motion(model, 1)
    state = _state(model, q, v)
    flat = FootContact("right", FOOT, POINTS, mu=0.8)
    j_flat, _ = flat.motion_constraint(state)
    j_toe, _ = ToeContact.from_flat(flat).motion_constraint(state)
    assert j_toe.shape == (5, model.nv)
    assert np.linalg.matrix_rank(j_toe) == 5
    # The toe rows are a weaker constraint than the flat foot's: inside its row space ...
    assert np.linalg.matrix_rank(np.vstack([j_flat, j_toe])) == 6
    # ... and what they leave free is the rotation about the sole's y axis (the toe line).
    fs = state.frame(FOOT)
    pitch_row = fs.rotation[:, 1] @ fs.jacobian[3:]
    assert np.linalg.matrix_rank(np.vstack([j_toe, pitch_row])) == 6


def test_toe_rows_match_finite_differences_of_the_toe_line_motion(model) -> None:
    """``J q̈ + drift`` of the rows (damping off) against the change of the toe line's midpoint
    velocity and the sole's roll/yaw rates over a short step of the motion."""
    q, v, qdd = _random_motion(model, 2)
    dt = 1e-6
    toe = ToeContact("right", FOOT, POINTS[:2], mu=0.8, motion_damping=0.0)

    def measured(qq: np.ndarray, vv: np.ndarray) -> np.ndarray:
        fs = _state(model, qq, vv).frame(FOOT)
        r = toe.points.mean(axis=0) @ fs.rotation.T
        v_mid = fs.velocity[:3] + np.cross(fs.velocity[3:], r)
        return np.r_[v_mid, fs.rotation[:, [0, 2]].T @ fs.velocity[3:]]

    jac, rhs = toe.motion_constraint(_state(model, q, v))
    predicted = jac @ qdd - rhs  # rhs = -drift with the damping off
    # Second-order central difference along q(t) = q ⊕ (v t + ½ q̈ t²), v(t) = v + q̈ t.
    ahead = measured(pin.integrate(model, q, v * dt + 0.5 * qdd * dt**2), v + qdd * dt)
    behind = measured(pin.integrate(model, q, -v * dt + 0.5 * qdd * dt**2), v - qdd * dt)
    # The roll/yaw rows differentiate the axis components of ω; d/dt(eᵀω) = eᵀω̇ because
    # ė = ω × e is orthogonal to ω, so both rows compare like with like.
    np.testing.assert_allclose(predicted, (ahead - behind) / (2 * dt), rtol=1e-5, atol=1e-5)


pytest.importorskip("mujoco")

from ljump.control.controller import ControlReference, ControllerGains, WholeBodyController  # noqa: E402
from ljump.control.robot import JOINT_NAMES, mujoco_to_pinocchio  # noqa: E402
from ljump.sim.jump import _running_robot  # noqa: E402


@pytest.fixture(scope="module")
def running_robot(humanoid_robot):
    robot, qpos = humanoid_robot
    return _running_robot(robot), qpos


def _standing_state(ctrl: WholeBodyController, qpos: np.ndarray, right_ankle: float, right_ankle_rate: float):
    qpos = qpos.copy()
    qvel = np.zeros(ctrl.robot.model.nv)
    i = JOINT_NAMES.index("right_ankle_pitch")
    qpos[7 + i] = right_ankle  # MuJoCo and Pinocchio share the hinge order after the free joint
    qvel[6 + i] = right_ankle_rate
    q, v = mujoco_to_pinocchio(qpos, qvel)
    return ctrl.measure(q, v)


def test_running_robot_frees_the_ankles_and_keeps_their_bounds_for_toe_off(running_robot) -> None:
    robot, _ = running_robot
    for foot in ("right", "left"):
        idx, lower = robot.toe_off[foot]
        assert JOINT_NAMES[idx] == f"{foot}_ankle_pitch"
        assert robot.joint_limits[0][idx] == -1e3  # freed for the flat foot
        assert lower == pytest.approx(float(robot.model.lowerPositionLimit[7 + idx]) + 0.05)  # the QP margin


@pytest.mark.parametrize(
    ("ankle", "rate", "rolls"),
    [(-0.2, 0.0, False), (-0.56, 0.0, True), (-0.5, -2.0, False), (-0.2, -20.0, False)],
    ids=["far", "past-the-bound", "near-but-predicted-inside", "fast-but-far"],
)
def test_a_stance_foot_rolls_onto_its_toes_only_at_its_ankle_bound(running_robot, ankle, rate, rolls) -> None:
    robot, qpos = running_robot
    ctrl = WholeBodyController(robot, ControllerGains(toe_off_margin=0.0))
    state = _standing_state(ctrl, qpos, ankle, rate)
    ctrl.solve(state, ControlReference(state.com, stance=frozenset({"right", "left"})))
    assert ("right" in ctrl.toe_off) is rolls
    contact = next(c for c in ctrl.contacts if c.name == "right")
    assert isinstance(contact, ToeContact) is rolls
    idx, lower = robot.toe_off["right"]
    # a foot that rolls past its bound keeps its angle as the bound (no jerk back inside)
    assert ctrl.joint_limits()[0][idx] == pytest.approx(min(lower, ankle) if rolls else -1e3)


def test_a_reference_without_toe_off_keeps_the_foot_flat_past_its_bound(running_robot) -> None:
    """``ControlReference.toe_off = False`` (a stance the state machine keeps flat-footed): the
    foot past its bound does not roll; the next tick that allows it, it does."""
    robot, qpos = running_robot
    ctrl = WholeBodyController(robot, ControllerGains(toe_off_margin=0.0))
    state = _standing_state(ctrl, qpos, -0.56, 0.0)
    ctrl.solve(state, ControlReference(state.com, stance=frozenset({"right", "left"}), toe_off=False))
    assert ctrl.toe_off == frozenset()
    assert not any(isinstance(c, ToeContact) for c in ctrl.contacts)
    ctrl.solve(state, ControlReference(state.com, stance=frozenset({"right", "left"})))
    assert ctrl.toe_off == {"right"}


def test_a_negative_toe_off_shift_lets_the_foot_roll_only_further_past_its_bound(running_robot) -> None:
    """``ControlReference.toe_off_shift`` is added to the gains' margin: at -0.2 rad the foot
    0.01 rad past its bound stays flat; 0.25 rad past it, it rolls."""
    robot, qpos = running_robot
    _, lower = robot.toe_off["right"]
    for ankle, rolls in ((lower - 0.01, False), (lower - 0.25, True)):
        ctrl = WholeBodyController(robot, ControllerGains(toe_off_margin=0.0))
        state = _standing_state(ctrl, qpos, ankle, 0.0)
        ctrl.solve(state, ControlReference(state.com, stance=frozenset({"right", "left"}), toe_off_shift=-0.2))
        assert ("right" in ctrl.toe_off) is rolls, ankle


def test_toe_off_ends_with_the_stance_and_is_off_by_default(running_robot) -> None:
    robot, qpos = running_robot
    ctrl = WholeBodyController(robot, ControllerGains(toe_off_margin=0.0))
    state = _standing_state(ctrl, qpos, -0.56, 0.0)
    ctrl.solve(state, ControlReference(state.com, stance=frozenset({"right", "left"})))
    assert ctrl.toe_off == {"right"}
    ctrl.solve(state, ControlReference(state.com, stance=frozenset({"left"})))
    assert ctrl.toe_off == frozenset()
    ctrl.solve(state, ControlReference(state.com, stance=frozenset({"right", "left"})))
    assert isinstance(next(c for c in ctrl.contacts if c.name == "right"), ToeContact)  # rolls again
    default = WholeBodyController(robot)
    default.solve(state, ControlReference(state.com, stance=frozenset({"right", "left"})))
    assert default.toe_off == frozenset()
    assert not any(isinstance(c, ToeContact) for c in default.contacts)
