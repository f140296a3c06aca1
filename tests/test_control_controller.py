"""WholeBodyController on the ljump humanoid: a feasible tick, and the QP failure path."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("mujoco")

from ljump.control.contacts import FootContact  # noqa: E402
from ljump.control.controller import ControlReference, ControllerGains, WholeBodyController  # noqa: E402
from ljump.control.robot import mujoco_to_pinocchio  # noqa: E402


@pytest.fixture(scope="module")
def setup(humanoid_robot):
    return humanoid_robot


def _poison(ctrl: WholeBodyController) -> None:
    """Replace the active contacts by ones that demand an impossible 1 MN normal force."""
    for c in list(ctrl.contacts):
        ctrl.contacts.add(FootContact(c.name, c.frame, c.points, c.mu, min_normal_force=1e6))


def test_standing_tick_supports_the_weight(setup) -> None:
    robot, qpos = setup
    ctrl = WholeBodyController(robot)
    q, v = mujoco_to_pinocchio(qpos, np.zeros(robot.model.nv))
    state = ctrl.measure(q, v)
    out = ctrl.solve(state, ControlReference(state.com))
    assert out.qp_ok and not out.recovered
    fz = sum(f[:, 2].sum() for f in out.forces.values())
    assert fz == pytest.approx(state.mass * 9.81, rel=0.02)
    assert np.all(np.abs(out.tau) <= robot.torque_limits + 1e-9)
    assert set(out.timing_ms) == {"state", "build", "solve", "total"}


def test_infeasible_qp_without_history_falls_back_to_pd(setup) -> None:
    robot, qpos = setup
    ctrl = WholeBodyController(robot, ControllerGains(fallback_kp=200.0, fallback_kd=0.0))
    q, v = mujoco_to_pinocchio(qpos, np.zeros(robot.model.nv))
    knee = 7 + 3  # right knee in q (free flyer 7, then hip yaw/roll/pitch)
    q[knee] += 0.1
    state = ctrl.measure(q, v)
    ctrl.set_stance(frozenset({"left", "right"}), state)
    _poison(ctrl)
    out = ctrl.solve(state, ControlReference(state.com))
    assert not out.qp_ok
    assert ctrl.qp_failures == 1 and ctrl.solver.failures == 1
    assert out.tau[3] == pytest.approx(-200.0 * 0.1, rel=1e-6)  # PD pulls the knee back
    assert np.all(np.isfinite(out.tau))


def test_infeasible_qp_after_success_replays_decayed_torques(setup) -> None:
    robot, qpos = setup
    gains = ControllerGains(fallback_decay=0.5)
    ctrl = WholeBodyController(robot, gains)
    q, v = mujoco_to_pinocchio(qpos, np.zeros(robot.model.nv))
    state = ctrl.measure(q, v)
    good = ctrl.solve(state, ControlReference(state.com))
    assert good.qp_ok
    _poison(ctrl)
    bad1 = ctrl.solve(state, ControlReference(state.com))
    bad2 = ctrl.solve(state, ControlReference(state.com))
    assert not bad1.qp_ok and not bad2.qp_ok
    np.testing.assert_allclose(bad1.tau, 0.5 * good.tau, atol=1e-9)
    np.testing.assert_allclose(bad2.tau, 0.25 * good.tau, atol=1e-9)
    assert ctrl.qp_failures == 2


def test_measure_mujoco_matches_pinocchio_conventions(setup) -> None:
    """Same CoM from MuJoCo's state (via the controller) and from MuJoCo itself."""
    import mujoco

    from ljump.sim.model import load_mujoco as _load

    robot, qpos = setup
    mj_model, mj_data = _load()
    mj_data.qpos[:] = qpos
    mj_data.qpos[3:7] = [np.cos(0.2), 0.0, 0.0, np.sin(0.2)]  # yawed base: conventions matter
    mj_data.qvel[:] = np.random.default_rng(1).standard_normal(mj_model.nv)
    mujoco.mj_forward(mj_model, mj_data)
    mujoco.mj_subtreeVel(mj_model, mj_data)
    state = WholeBodyController(robot).measure_mujoco(mj_data.qpos, mj_data.qvel)
    np.testing.assert_allclose(state.com, mj_data.subtree_com[1], atol=1e-9)
    np.testing.assert_allclose(state.com_velocity, mj_data.subtree_linvel[1], atol=1e-9)
    site = mj_model.site("left_foot").id
    np.testing.assert_allclose(state.frame("left_foot").position, mj_data.site_xpos[site], atol=1e-9)


def test_joint_range_conflict_is_answered_by_the_recovery_qp(setup) -> None:
    """An elbow swinging into its range end faster than its 80 N m can stop it makes the rigid
    QP infeasible (HiGHS agrees); the recovery QP (range rows softened) is feasible and gives
    torques within the limits."""
    from scipy.optimize import linprog

    from ljump.control.qp import build_qp
    from ljump.control.robot import JOINT_NAMES

    robot, qpos = setup
    ctrl = WholeBodyController(robot)
    q, v = mujoco_to_pinocchio(qpos, np.zeros(robot.model.nv))
    elbow = JOINT_NAMES.index("right_elbow")
    q[7 + elbow] = robot.joint_limits[1][elbow] - 0.01
    v[6 + elbow] = 80.0  # rad/s towards the range end
    state = ctrl.measure(q, v)
    out = ctrl.solve(state, ControlReference(state.com))
    assert out.qp_ok and out.status.startswith("recovered") and out.recovered
    assert ctrl.recoveries == 1 and ctrl.qp_failures == 0 and ctrl.solver.failures == 1
    assert np.all(np.abs(out.tau) <= robot.torque_limits + 1e-9)

    def feasible(slack: float | None) -> bool:
        p = build_qp(state, ctrl.active_tasks(ControlReference(state.com)), ctrl.contacts,
                     torque_limits=robot.torque_limits, joint_limits=robot.joint_limits,
                     joint_limit_slack_weight=slack)
        up, lo = p.u < 1e19, p.l > -1e19
        res = linprog(np.zeros(p.n), A_ub=np.vstack([p.C[up], -p.C[lo]]), b_ub=np.r_[p.u[up], -p.l[lo]],
                      A_eq=p.A, b_eq=p.b, bounds=[(None, None)] * p.n, method="highs")
        return res.status == 0

    assert not feasible(None) and feasible(100.0)
    no_recovery = WholeBodyController(robot, ControllerGains(recovery_limit_weight=None))
    assert not no_recovery.solve(state, ControlReference(state.com)).qp_ok


def test_commanded_torques_are_rounded_for_repeatable_runs(setup) -> None:
    from ljump.control.controller import TORQUE_DECIMALS

    robot, qpos = setup
    ctrl = WholeBodyController(robot)
    q, v = mujoco_to_pinocchio(qpos, np.zeros(robot.model.nv))
    out = ctrl.solve(ctrl.measure(q, v), ControlReference(ctrl.measure(q, v).com))
    np.testing.assert_array_equal(out.tau, np.round(out.tau, TORQUE_DECIMALS))


def test_the_planned_momentum_rate_is_the_planned_contact_wrench(setup) -> None:
    """``RobotState.centroidal_momentum_rate`` of the QP's q̈ is the wrench its contact forces
    put on the body about the CoM, plus gravity: the floating-base rows of the dynamics are the
    whole body's Newton-Euler equations (the record behind sim.json's planned_angular_impulse)."""
    robot, qpos = setup
    ctrl = WholeBodyController(robot)
    rng = np.random.default_rng(3)
    v = 0.2 * rng.standard_normal(robot.model.nv)  # a moving body: Ȧ_g v matters
    q, v = mujoco_to_pinocchio(qpos, v)
    state = ctrl.measure(q, v)
    # a CoM target ahead and an angular-momentum target: the QP plans a moment about the CoM
    out = ctrl.solve(state, ControlReference(state.com + np.array([0.03, 0.0, 0.0]), angular_momentum=np.array([0.0, 2.0, 0.0])))
    assert out.qp_ok and not out.recovered
    force, moment = np.array([0.0, 0.0, -state.mass * 9.81]), np.zeros(3)
    for contact in ctrl.contacts:
        for point, f in zip(contact.point_positions(state), out.forces[contact.name]):
            force += f
            moment += np.cross(point - state.com, f)
    rate = state.centroidal_momentum_rate(out.qdd)
    assert np.linalg.norm(moment) > 5.0  # not a trivially zero moment
    np.testing.assert_allclose(rate[:3], force, atol=1e-5 * state.mass * 9.81)
    np.testing.assert_allclose(rate[3:], moment, atol=1e-5 * float(np.linalg.norm(moment)))
