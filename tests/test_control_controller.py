"""WholeBodyController on the ljump humanoid: a feasible tick, and the QP failure path."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("mujoco")

from ljump.control.contacts import FootContact  # noqa: E402
from ljump.control.controller import ControlReference, ControllerGains, WholeBodyController  # noqa: E402
from ljump.control.robot import load_pinocchio, mujoco_to_pinocchio  # noqa: E402
from ljump.sim.bridge import controller_robot  # noqa: E402
from ljump.sim.model import load_mujoco  # noqa: E402
from ljump.sim.scenarios import nominal_qpos  # noqa: E402


@pytest.fixture(scope="module")
def setup():
    mj_model, _ = load_mujoco()
    pin_model, _ = load_pinocchio()
    qpos = nominal_qpos(mj_model)
    return controller_robot(mj_model, pin_model, qpos), qpos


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
    assert out.qp_ok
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
