"""Pinocchio model of the humanoid and the MuJoCo <-> Pinocchio state conventions.

Both libraries read the same ``models/humanoid.xml``; the hinge joints come in the same order
(:data:`ljump.sim.model.JOINT_NAMES`, checked by name on load), so only the free-flyer block
differs (verified numerically in ``tests/test_model_agreement.py``):

============  ==================================  ==========================================
quantity      MuJoCo (``qpos``, ``qvel``)          Pinocchio (``q``, ``v``)
============  ==================================  ==========================================
position      ``[x y z]`` world [m]                same
orientation   quaternion ``[qw qx qy qz]``         quaternion ``[qx qy qz qw]``
lin. vel.     pelvis origin velocity, world axes   same velocity in pelvis axes: ``R^T v_w``
ang. vel.     pelvis axes                          pelvis axes (same numbers)
hinges        ``qpos[7:]``, ``qvel[6:]``           ``q[7:]``, ``v[6:]`` (same numbers)
============  ==================================  ==========================================

With ``T = blockdiag(R, I_{nv-3})`` (``R`` = world_R_pelvis) the velocities relate by
``qvel = T v``, so generalized forces relate by ``f_pin = T^T f_mj`` and mass matrices by
``M_pin = T^T M_mj T``. Actuator ``i`` drives hinge ``i`` with gear 1, so MuJoCo ``ctrl`` equals
Pinocchio ``tau[6:]`` (joint torques [N m]).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ljump.errors import ConfigError

# Kept in sync with ljump.sim.model (not imported, so control code never needs MuJoCo).
_LEGS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
_ARMS = ("shoulder_pitch", "shoulder_roll", "elbow")
JOINT_NAMES: tuple[str, ...] = (
    *(f"right_{j}" for j in _LEGS),
    *(f"left_{j}" for j in _LEGS),
    "waist_yaw",
    "waist_roll",
    "waist_pitch",
    *(f"right_{j}" for j in _ARMS),
    *(f"left_{j}" for j in _ARMS),
)
"""Actuated joints in model order: ``q[7 + i]``, ``v[6 + i]``, ``tau[6 + i]`` belong to entry i."""

ROOT_JOINT = "root"
FOOT_FRAMES: tuple[str, str] = ("right_foot", "left_foot")
"""Sole-centre operational frames (MJCF sites): origin mid-sole, axes of the foot."""
SOLE_HALF_LENGTH = 0.11  # [m] sole-frame x of the toe/heel contact points (+-)
SOLE_HALF_WIDTH = 0.04  # [m] sole-frame y of the inner/outer contact points (+-)
SOLE_CORNERS: tuple[tuple[float, float, float], ...] = tuple(
    (sx * SOLE_HALF_LENGTH, sy * SOLE_HALF_WIDTH, 0.0) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)
)
"""Where the four corner spheres touch flat ground, in the sole frame (``right_foot`` /
``left_foot``) [m]: the support rectangle for friction pyramids and centre-of-pressure limits."""
PELVIS_FRAME = "pelvis"
TORSO_FRAME = "torso"

NQ_BASE = 7  # free-flyer configuration size
NV_BASE = 6  # free-flyer velocity size


def default_model_path() -> Path:
    """``<repo>/models/humanoid.xml`` (same file as :func:`ljump.sim.model.model_path`)."""
    path = Path(__file__).resolve().parents[2] / "models" / "humanoid.xml"
    if not path.is_file():
        raise ConfigError(f"humanoid model not found at {path}; pass an explicit model path")
    return path


def load_pinocchio(path: str | Path | None = None) -> tuple[pin.Model, pin.Data]:
    """Build the Pinocchio model of the humanoid with its free-flyer root.

    Pinocchio 4.1's MJCF parser turns the ``<freejoint name="root">`` into a
    ``JointModelFreeFlyer`` with an identity placement (so ``q[:3]`` is the pelvis position in
    the world, as MuJoCo's ``qpos[:3]``), reads ``armature`` into ``model.armature`` (which
    ``crba``/``aba`` add to the joint-space inertia, as MuJoCo does) and ``actuatorfrcrange``
    into ``model.effortLimit``. All three are checked here, with the joint order.

    Raises:
        ConfigError: the file is missing or the model does not have the expected structure.
    """
    p = Path(path) if path is not None else default_model_path()
    if not p.is_file():
        raise ConfigError(f"model file {p} does not exist")
    model = pin.buildModelFromMJCF(str(p))
    root_id = model.getJointId(ROOT_JOINT) if model.existJointName(ROOT_JOINT) else -1
    if root_id != 1 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ConfigError(f"{p}: joint 1 must be the free joint {ROOT_JOINT!r}")
    if not model.jointPlacements[1].isIdentity():
        raise ConfigError(f"{p}: the root body must not be offset from the world origin in Pinocchio")
    names = tuple(model.names[2:])
    if names != JOINT_NAMES:
        raise ConfigError(f"{p}: joints {list(names)} differ from the expected {list(JOINT_NAMES)}")
    for jid in range(2, model.njoints):
        if model.joints[jid].nv != 1:
            raise ConfigError(f"{p}: joint {model.names[jid]!r} is not a single hinge")
    if not np.all(np.isfinite(model.effortLimit[NV_BASE:])):
        raise ConfigError(f"{p}: every hinge needs an actuatorfrcrange (torque limit)")
    for frame in (*FOOT_FRAMES, PELVIS_FRAME, TORSO_FRAME):
        if not model.existFrame(frame):
            raise ConfigError(f"{p}: frame {frame!r} is missing")
    return model, model.createData()


def torque_limits(model: pin.Model) -> np.ndarray:
    """Torque limit of each actuated joint [N m], in :data:`JOINT_NAMES` order."""
    return np.array(model.effortLimit[NV_BASE:], dtype=float)


def _rotation_wxyz(quat_wxyz: np.ndarray) -> np.ndarray:
    """world_R_body of a unit quaternion given scalar-first; the quaternion is normalised."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float) / np.linalg.norm(quat_wxyz)
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


def mujoco_to_pinocchio(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convert a MuJoCo state to Pinocchio's ``(q, v)`` (new arrays; inputs untouched).

    Args:
        qpos: MuJoCo generalized positions, ``[p(3), quat wxyz(4), hinges]``.
        qvel: MuJoCo generalized velocities, ``[v_world(3), omega_body(3), hinges]``.

    Returns:
        ``q = [p, quat xyzw (normalised), hinges]`` and ``v = [R^T v_world, omega_body, hinges]``.
    """
    qpos = np.asarray(qpos, dtype=float)
    qvel = np.asarray(qvel, dtype=float)
    quat = qpos[3:7] / np.linalg.norm(qpos[3:7])
    q = qpos.copy()
    q[3:6] = quat[1:4]
    q[6] = quat[0]
    v = qvel.copy()
    v[0:3] = _rotation_wxyz(quat).T @ qvel[0:3]
    return q, v


def pinocchio_to_mujoco(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`mujoco_to_pinocchio`: Pinocchio ``(q, v)`` to MuJoCo ``(qpos, qvel)``."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    quat_xyzw = q[3:7] / np.linalg.norm(q[3:7])
    qpos = q.copy()
    qpos[3] = quat_xyzw[3]
    qpos[4:7] = quat_xyzw[0:3]
    qvel = v.copy()
    qvel[0:3] = _rotation_wxyz(qpos[3:7]) @ v[0:3]
    return qpos, qvel


def velocity_map(qpos: np.ndarray, nv: int) -> np.ndarray:
    """Matrix ``T`` with ``qvel = T v`` at configuration ``qpos`` (MuJoCo layout), shape (nv, nv)."""
    t = np.eye(nv)
    t[0:3, 0:3] = _rotation_wxyz(np.asarray(qpos, dtype=float)[3:7])
    return t


def mujoco_force_to_pinocchio(qpos: np.ndarray, qfrc: np.ndarray) -> np.ndarray:
    """Generalized force dual to MuJoCo's ``qvel`` -> dual to Pinocchio's ``v`` (``T^T f``).

    Only the free-flyer force changes (world axes -> pelvis axes); joint torques are equal.
    """
    f = np.asarray(qfrc, dtype=float).copy()
    f[0:3] = _rotation_wxyz(np.asarray(qpos, dtype=float)[3:7]).T @ f[0:3]
    return f


def mujoco_qacc_to_pinocchio(qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
    """MuJoCo ``qacc`` to Pinocchio's ``a = dv/dt``.

    ``v_lin = R^T v_world`` gives ``d v_lin/dt = R^T a_world - omega x v_lin`` (omega in pelvis
    axes); angular and hinge accelerations are equal.
    """
    _, v = mujoco_to_pinocchio(qpos, qvel)
    a = np.asarray(qacc, dtype=float).copy()
    rot = _rotation_wxyz(np.asarray(qpos, dtype=float)[3:7])
    a[0:3] = rot.T @ a[0:3] - np.cross(v[3:6], v[0:3])
    return a


def actuator_torques(tau: np.ndarray) -> np.ndarray:
    """MuJoCo ``ctrl`` (actuator order) from a Pinocchio generalized force of size nv or nv-6."""
    tau = np.asarray(tau, dtype=float)
    if tau.shape[0] == len(JOINT_NAMES) + NV_BASE:
        return tau[NV_BASE:].copy()
    if tau.shape[0] != len(JOINT_NAMES):
        raise ValueError(f"expected {len(JOINT_NAMES)} or {len(JOINT_NAMES) + NV_BASE} torques, got {tau.shape[0]}")
    return tau.copy()


def joint_v_index(model: pin.Model, name: str) -> int:
    """Index of hinge ``name`` in ``v``/``tau`` (``q`` index is this + 1, after the quaternion)."""
    if not model.existJointName(name):
        raise ConfigError(f"unknown joint {name!r}; expected one of {list(JOINT_NAMES)}")
    return int(model.joints[model.getJointId(name)].idx_v)


def stand_configuration(model: pin.Model) -> np.ndarray:
    """The MJCF ``stand`` keyframe as a Pinocchio ``q`` (knees bent 0.3 rad, soles on z = 0)."""
    if "stand" not in model.referenceConfigurations:
        raise ConfigError("the model has no 'stand' keyframe")
    return np.array(model.referenceConfigurations["stand"], dtype=float)
