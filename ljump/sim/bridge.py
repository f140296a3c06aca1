"""Build the controller's robot description from the one MJCF (MuJoCo model + Pinocchio model).

Everything the controller needs that is a *property of the simulated robot* — sole corner
points, ground friction, torque limits, joint damping — is read here from the compiled MuJoCo
model, so the controller and the simulator cannot silently disagree.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from ljump.control.controller import ControllerRobot
from ljump.control.robot import FOOT_FRAMES, JOINT_NAMES, PELVIS_FRAME, TORSO_FRAME, mujoco_to_pinocchio, torque_limits
from ljump.errors import ConfigError
from ljump.sim.model import ARM_JOINTS, FOOT_CONTACT_GEOMS, LEG_JOINTS, WAIST_JOINTS

#: controller contact name -> MuJoCo sole site / Pinocchio frame
FEET: dict[str, str] = {"right": FOOT_FRAMES[0], "left": FOOT_FRAMES[1]}


def foot_corner_points(model: mujoco.MjModel, side: str) -> np.ndarray:
    """Bottoms of the contact spheres of foot ``side`` in the sole-site frame [m], shape (4, 3).

    A sphere touches flat ground at its lowest point, so the force acts at centre - radius
    along the sole normal; that is where the controller places its point forces.
    """
    site = model.site(FEET[side])
    rot_site = np.empty(9)
    mujoco.mju_quat2Mat(rot_site, site.quat)
    rot_site = rot_site.reshape(3, 3)
    points = []
    for name in FOOT_CONTACT_GEOMS[side]:
        geom = model.geom(name)
        if int(geom.bodyid[0]) != int(site.bodyid[0]):
            raise ConfigError(f"contact geom {name!r} is not on the body of site {FEET[side]!r}")
        local = rot_site.T @ (geom.pos - site.pos)
        local[2] -= float(geom.size[0])
        points.append(local)
    return np.array(points)


def ground_friction(model: mujoco.MjModel) -> float:
    """Sliding friction of the foot contacts (MuJoCo uses the max over the geom pair; the
    foot geoms carry the value that wins, see models/humanoid.xml)."""
    ids = [model.geom(n).id for names in FOOT_CONTACT_GEOMS.values() for n in names]
    return float(np.min(model.geom_friction[ids, 0]))


def nominal_configuration(mj_model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """Pinocchio configuration of a MuJoCo ``qpos`` (used as posture target)."""
    q, _ = mujoco_to_pinocchio(qpos, np.zeros(mj_model.nv))
    return q


def joint_limits(pin_model: pin.Model, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Actuated joint ranges shrunk by ``margin`` [rad] on each side (Pinocchio order)."""
    nq_base = pin_model.nq - (pin_model.nv - 6)
    lo = np.array(pin_model.lowerPositionLimit[nq_base:], dtype=float) + margin
    hi = np.array(pin_model.upperPositionLimit[nq_base:], dtype=float) - margin
    return lo, np.maximum(hi, lo)


def controller_robot(
    mj_model: mujoco.MjModel,
    pin_model: pin.Model,
    qpos_nominal: np.ndarray,
    *,
    limit_margin: float = 0.05,
) -> ControllerRobot:
    """The :class:`ControllerRobot` of the humanoid, with posture targets at ``qpos_nominal``.

    ``limit_margin`` [rad] keeps the QP's joint-limit bounds inside MuJoCo's ranges, so the
    simulator's limit constraint (which the QP does not model) never engages.
    """
    damping = np.array(mj_model.dof_damping, dtype=float)
    return ControllerRobot(
        model=pin_model,
        feet=FEET,
        foot_points={side: foot_corner_points(mj_model, side) for side in FEET},
        mu=ground_friction(mj_model),
        torso_frame=TORSO_FRAME,
        pelvis_frame=PELVIS_FRAME,
        torque_limits=torque_limits(pin_model),
        posture_joints=(
            *(f"right_{j}" for j in LEG_JOINTS),
            *(f"left_{j}" for j in LEG_JOINTS),
            *WAIST_JOINTS,
        ),
        arm_joints=(*(f"right_{j}" for j in ARM_JOINTS), *(f"left_{j}" for j in ARM_JOINTS)),
        q_nominal=nominal_configuration(mj_model, qpos_nominal),
        joint_damping=damping if np.any(damping) else None,
        joint_limits=joint_limits(pin_model, limit_margin),
    )


__all__ = ["FEET", "JOINT_NAMES", "controller_robot", "foot_corner_points", "ground_friction"]
