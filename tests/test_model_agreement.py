"""MuJoCo and Pinocchio read models/humanoid.xml into the same rigid-body model.

At random configurations and velocities (free base anywhere, any orientation, hinges inside
their ranges) the two libraries must agree, after the free-flyer convention change
``qvel = T v``, on the mass matrix, the bias forces, the CoM, the foot-site poses and Jacobians,
and the forward dynamics. The conventions themselves are checked by finite differences.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from ljump.control import robot
from ljump.sim import model as simmodel

N_SAMPLES = 10
RTOL = 1e-6

Models = tuple[mujoco.MjModel, mujoco.MjData, pin.Model, pin.Data]


@pytest.fixture(scope="module")
def models() -> Models:
    mm, md = simmodel.load_mujoco()
    pm, pd = robot.load_pinocchio()
    return mm, md, pm, pd


def random_state(mm: mujoco.MjModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A MuJoCo (qpos, qvel) with a random base pose and hinges inside their ranges."""
    qpos = mm.qpos0.copy()
    qpos[:3] = rng.normal(size=3) + np.array([0.0, 0.0, 2.0])
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    qpos[7:] = rng.uniform(mm.jnt_range[1:, 0], mm.jnt_range[1:, 1])
    qvel = rng.normal(size=mm.nv) * 2.0
    return qpos, qvel


def states(mm: mujoco.MjModel) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(7)
    return [random_state(mm, rng) for _ in range(N_SAMPLES)]


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))


def mj_forward(mm: mujoco.MjModel, md: mujoco.MjData, qpos: np.ndarray, qvel: np.ndarray) -> None:
    md.qpos[:] = qpos
    md.qvel[:] = qvel
    md.ctrl[:] = 0.0
    mujoco.mj_forward(mm, md)


def test_joint_order_and_names_match(models: Models) -> None:
    mm, _, pm, _ = models
    mj_names = [mm.joint(j).name for j in range(mm.njnt)]
    assert mj_names == list(pm.names[1:])
    assert tuple(mj_names[1:]) == simmodel.JOINT_NAMES == robot.JOINT_NAMES
    assert [mm.actuator(a).name for a in range(mm.nu)] == list(robot.JOINT_NAMES)
    assert pm.nq == mm.nq and pm.nv == mm.nv


def test_conversion_round_trip(models: Models) -> None:
    mm, _, _, _ = models
    for qpos, qvel in states(mm):
        q, v = robot.mujoco_to_pinocchio(qpos, qvel)
        qpos2, qvel2 = robot.pinocchio_to_mujoco(q, v)
        np.testing.assert_allclose(qpos2, qpos, atol=1e-12)
        np.testing.assert_allclose(qvel2, qvel, atol=1e-12)
        assert q[6] == pytest.approx(qpos[3])  # scalar part moves from first to last


def test_velocity_convention_by_finite_differences(models: Models) -> None:
    """Integrating qvel in MuJoCo and the converted v in Pinocchio gives the same pose."""
    mm, _, pm, _ = models
    dt = 1e-6
    for qpos, qvel in states(mm):
        q, v = robot.mujoco_to_pinocchio(qpos, qvel)
        qpos_next = qpos.copy()
        mujoco.mj_integratePos(mm, qpos_next, qvel, dt)
        q_next = pin.integrate(pm, q, v * dt)
        q_from_mj, _ = robot.mujoco_to_pinocchio(qpos_next, qvel)
        # position and hinges differ by O(dt^2) only; compare the finite-difference velocities
        np.testing.assert_allclose(pin.difference(pm, q, q_from_mj) / dt, pin.difference(pm, q, q_next) / dt,
                                   atol=1e-5)
        # and the world-frame linear velocity is what MuJoCo stores in qvel[:3]
        np.testing.assert_allclose((qpos_next[:3] - qpos[:3]) / dt, qvel[:3], atol=1e-5)


def test_mass_matrix_agrees(models: Models) -> None:
    mm, md, pm, pd = models
    worst = 0.0
    for qpos, qvel in states(mm):
        mj_forward(mm, md, qpos, qvel)
        m_mj = np.zeros((mm.nv, mm.nv))
        mujoco.mj_fullM(mm, md, m_mj)
        q, _ = robot.mujoco_to_pinocchio(qpos, qvel)
        m_pin = pin.crba(pm, pd, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        t = robot.velocity_map(qpos, mm.nv)
        worst = max(worst, rel_err(t.T @ m_mj @ t, m_pin))
    assert worst < RTOL


def test_armature_is_in_both_models(models: Models) -> None:
    mm, _, pm, _ = models
    np.testing.assert_allclose(pm.armature[6:], mm.dof_armature[6:])
    assert np.all(mm.dof_armature[6:] > 0.0)
    np.testing.assert_allclose(mm.dof_damping, 0.0)
    np.testing.assert_allclose(pm.damping, 0.0)


def test_bias_forces_agree(models: Models) -> None:
    """rnea(q, v, 0) = T^T (qfrc_bias + M_mj Tdot v) with Tdot v = [R (omega x v_lin); 0]."""
    mm, md, pm, pd = models
    worst = 0.0
    for qpos, qvel in states(mm):
        mj_forward(mm, md, qpos, qvel)
        m_mj = np.zeros((mm.nv, mm.nv))
        mujoco.mj_fullM(mm, md, m_mj)
        q, v = robot.mujoco_to_pinocchio(qpos, qvel)
        t = robot.velocity_map(qpos, mm.nv)
        tdot_v = np.zeros(mm.nv)
        tdot_v[:3] = t[:3, :3] @ np.cross(v[3:6], v[:3])
        b_mj = robot.mujoco_force_to_pinocchio(qpos, md.qfrc_bias + m_mj @ tdot_v)
        b_pin = pin.rnea(pm, pd, q, v, np.zeros(pm.nv))
        worst = max(worst, rel_err(b_mj, b_pin))
    assert worst < RTOL


def test_forward_dynamics_agree(models: Models) -> None:
    """MuJoCo qacc under random torques (robot in the air) equals Pinocchio's aba."""
    mm, md, pm, pd = models
    rng = np.random.default_rng(3)
    for qpos, qvel in states(mm):
        qpos = qpos.copy()
        qpos[2] = 5.0  # far above the floor: no contact
        tau = rng.uniform(-1.0, 1.0, size=mm.nu) * mm.actuator_ctrlrange[:, 1]
        mj_forward(mm, md, qpos, qvel)
        md.ctrl[:] = tau
        mujoco.mj_forward(mm, md)
        assert md.ncon == 0
        q, v = robot.mujoco_to_pinocchio(qpos, qvel)
        a_pin = pin.aba(pm, pd, q, v, np.concatenate([np.zeros(6), tau]))
        a_mj = robot.mujoco_qacc_to_pinocchio(qpos, qvel, md.qacc)
        assert rel_err(a_mj, a_pin) < RTOL


def test_center_of_mass_agrees(models: Models) -> None:
    mm, md, pm, pd = models
    for qpos, qvel in states(mm):
        mj_forward(mm, md, qpos, qvel)
        q, _ = robot.mujoco_to_pinocchio(qpos, qvel)
        com = pin.centerOfMass(pm, pd, q)
        np.testing.assert_allclose(com, md.subtree_com[mm.body("pelvis").id], rtol=0, atol=RTOL * np.linalg.norm(com))


@pytest.mark.parametrize("site", ["right_foot", "left_foot", "right_hip", "left_hip"])
def test_frame_poses_and_jacobians_agree(models: Models, site: str) -> None:
    """mj_jacSite (world axes, w.r.t. qvel) = Pinocchio LOCAL_WORLD_ALIGNED Jacobian T^-1."""
    mm, md, pm, pd = models
    sid = mm.site(site).id
    fid = pm.getFrameId(site)
    for qpos, qvel in states(mm):
        mj_forward(mm, md, qpos, qvel)
        jacp = np.zeros((3, mm.nv))
        jacr = np.zeros((3, mm.nv))
        mujoco.mj_jacSite(mm, md, jacp, jacr, sid)
        q, _ = robot.mujoco_to_pinocchio(qpos, qvel)
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        j_pin = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        t = robot.velocity_map(qpos, mm.nv)
        j_mj = np.vstack([jacp, jacr]) @ t
        assert rel_err(j_mj, j_pin) < RTOL
        np.testing.assert_allclose(pd.oMf[fid].translation, md.site_xpos[sid], atol=1e-9)
        np.testing.assert_allclose(pd.oMf[fid].rotation, md.site_xmat[sid].reshape(3, 3), atol=1e-9)


def test_torque_limits_agree(models: Models) -> None:
    mm, _, pm, _ = models
    limits = robot.torque_limits(pm)
    assert np.all(np.isfinite(limits)) and np.all(limits > 0)
    np.testing.assert_allclose(mm.actuator_ctrlrange[:, 1], limits)
    np.testing.assert_allclose(mm.actuator_ctrlrange[:, 0], -limits)
    np.testing.assert_allclose(simmodel.MjIndex.of(mm).torque_limit, limits)


def test_stand_keyframe_is_the_same_in_both_models(models: Models) -> None:
    mm, _, pm, _ = models
    qpos = mm.key("stand").qpos.copy()
    q, _ = robot.mujoco_to_pinocchio(qpos, np.zeros(mm.nv))
    np.testing.assert_allclose(pm.referenceConfigurations["stand"], q, atol=1e-12)
    expected = simmodel.standing_qpos(mm, knee=0.3)
    legs = slice(0, 7 + 12)
    np.testing.assert_allclose(qpos[legs], expected[legs], atol=1e-6)


def test_pinocchio_joint_indices_and_stand(models: Models) -> None:
    mm, md, pm, pd = models
    for name in robot.JOINT_NAMES:
        assert robot.joint_v_index(pm, name) == mm.joint(name).dofadr[0]
    with pytest.raises(robot.ConfigError):
        robot.joint_v_index(pm, "tail")
    q = robot.stand_configuration(pm)
    pin.framesForwardKinematics(pm, pd, q)
    for frame in robot.FOOT_FRAMES:
        assert pd.oMf[pm.getFrameId(frame)].translation[2] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(robot.actuator_torques(np.arange(pm.nv, dtype=float)), np.arange(6, pm.nv))
    with pytest.raises(ValueError):
        robot.actuator_torques(np.zeros(5))


def test_sole_corners_are_the_contact_sphere_bottoms(models: Models) -> None:
    """robot.SOLE_CORNERS (sole frame) = the lowest points of MuJoCo's corner spheres."""
    mm, md, _, _ = models
    mujoco.mj_resetData(mm, md)
    mujoco.mj_forward(mm, md)
    for side in ("right", "left"):
        site = mm.site(f"{side}_foot").id
        rot = md.site_xmat[site].reshape(3, 3)
        bottoms = []
        for name in simmodel.FOOT_CONTACT_GEOMS[side]:
            g = mm.geom(name).id
            low = md.geom_xpos[g] - np.array([0.0, 0.0, mm.geom_size[g][0]])
            bottoms.append(rot.T @ (low - md.site_xpos[site]))
        got = sorted(tuple(np.round(b, 9)) for b in bottoms)
        want = sorted(tuple(np.round(c, 9)) for c in np.array(robot.SOLE_CORNERS))
        np.testing.assert_allclose(got, want, atol=1e-9)
