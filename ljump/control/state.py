"""Whole-body kinematic and dynamic state of the robot, computed once per control tick.

:class:`RobotState` runs every Pinocchio algorithm the tasks, contacts and the QP need exactly
once for a given ``(q, v)`` and stores the results as plain NumPy arrays. Tasks and contacts only
read from it, so adding a task never adds a kinematics pass (the Pink ``Configuration`` idea).

Conventions (Pinocchio): ``q`` has the free-flyer first as ``[x y z qx qy qz qw]`` and ``v`` has
the base twist expressed in the *base* (local) frame. Frame quantities stored here are in the
``LOCAL_WORLD_ALIGNED`` convention: origin at the frame, axes of the world, linear part first.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ljump.errors import LjumpError

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def frame_id(model: pin.Model, name: str) -> int:
    """Id of frame ``name``, preferring an operational frame (an MJCF site) over a body of the
    same name: the MJCF parser makes both for ``<site name="left_foot">`` in body ``left_foot``."""
    if model.existFrame(name, pin.FrameType.OP_FRAME):
        return int(model.getFrameId(name, pin.FrameType.OP_FRAME))
    if not model.existFrame(name):
        raise LjumpError(f"frame {name!r} does not exist in the Pinocchio model")
    return int(model.getFrameId(name))


@dataclass(frozen=True, eq=False)
class FrameState:
    """Kinematics of one operational frame.

    Attributes:
        name: Pinocchio frame name.
        position: frame origin in the world [m], shape (3,).
        rotation: frame orientation, world_R_frame, shape (3, 3).
        velocity: ``[v; omega]`` of the frame origin in world axes [m/s, rad/s], shape (6,).
        jacobian: maps ``v`` to ``velocity``, shape (6, nv).
        drift: ``Jdot v`` as the classical acceleration of the origin at zero ``q̈``
            [m/s², rad/s²], shape (6,). With it, frame acceleration = ``J q̈ + drift``.
    """

    name: str
    position: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray
    jacobian: np.ndarray
    drift: np.ndarray


@dataclass(frozen=True, eq=False)
class RobotState:
    """Everything the controller needs about the robot at one instant.

    Attributes:
        model: the Pinocchio model (read-only use: index look-ups by tasks).
        q: configuration, shape (nq,).
        v: generalized velocity, shape (nv,).
        mass: total mass [kg].
        mass_matrix: joint-space inertia ``M(q)`` incl. armature [kg m²], shape (nv, nv).
        nonlinear: ``h(q, v)`` = Coriolis + gravity (+ joint viscous damping if given) [N, N m].
        centroidal_map: ``A_g(q)`` so that centroidal momentum ``[p; k] = A_g v``, about the CoM,
            world axes [kg m/s, kg m²/s], shape (6, nv).
        centroidal_drift: ``Ȧ_g v``, shape (6,). Momentum rate = ``A_g q̈ + Ȧ_g v``.
        com: centre of mass [m], shape (3,).
        com_velocity: CoM velocity [m/s], shape (3,).
        frames: per requested frame name, its :class:`FrameState`.
    """

    model: pin.Model
    q: np.ndarray
    v: np.ndarray
    mass: float
    mass_matrix: np.ndarray
    nonlinear: np.ndarray
    centroidal_map: np.ndarray
    centroidal_drift: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    frames: Mapping[str, FrameState] = field(default_factory=dict)

    @property
    def nv(self) -> int:
        """Number of generalized velocities."""
        return int(self.model.nv)

    @property
    def centroidal_momentum(self) -> np.ndarray:
        """Centroidal momentum ``[p; k]`` [kg m/s, kg m²/s], shape (6,)."""
        return self.centroidal_map @ self.v

    def centroidal_momentum_rate(self, qdd: np.ndarray) -> np.ndarray:
        """``ḣ = A_g q̈ + Ȧ_g v`` at joint accelerations ``qdd`` (nv,): the rate of centroidal
        momentum [N, N m], shape (6,). For a QP's planned ``q̈`` it is the net external wrench
        about the CoM (gravity included in the force) that the QP plans."""
        return self.centroidal_map @ np.asarray(qdd, dtype=float) + self.centroidal_drift

    def frame(self, name: str) -> FrameState:
        """The :class:`FrameState` of ``name``; raises :class:`LjumpError` if not computed."""
        try:
            return self.frames[name]
        except KeyError:
            raise LjumpError(
                f"frame {name!r} was not requested when the RobotState was built; "
                f"available: {sorted(self.frames)}"
            ) from None

    @classmethod
    def compute(
        cls,
        model: pin.Model,
        data: pin.Data,
        q: np.ndarray,
        v: np.ndarray,
        frame_names: Iterable[str] = (),
        *,
        joint_damping: np.ndarray | None = None,
    ) -> RobotState:
        """Run the Pinocchio algorithms once and collect the results.

        Args:
            model, data: Pinocchio model and a scratch ``Data`` reused across ticks.
            q, v: configuration (nq,) and velocity (nv,).
            frame_names: operational frames whose placement, Jacobian and drift are needed.
            joint_damping: viscous damping per dof [N m s/rad], shape (nv,), added to ``h`` so the
                controller compensates the simulator's passive joint damping. ``None``: none.
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        mass_matrix = pin.crba(model, data, q)
        # crba fills only the upper triangle.
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        nonlinear = np.array(pin.nonLinearEffects(model, data, q, v))
        if joint_damping is not None:
            nonlinear = nonlinear + np.asarray(joint_damping, dtype=float) * v
        # Ag and dAg (and data.J, data.dJ) in one pass; dAg v is the momentum drift.
        pin.computeCentroidalMapTimeVariation(model, data, q, v)
        centroidal_map = np.array(data.Ag)
        centroidal_drift = np.array(data.dAg) @ v
        com = np.array(pin.centerOfMass(model, data, q, v))
        com_velocity = np.array(data.vcom[0])
        # Accelerations at q̈ = 0 give the frame drifts; this call must come after every
        # algorithm above since they overwrite the kinematic buffers in ``data``.
        pin.computeJointJacobians(model, data, q)
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        frames: dict[str, FrameState] = {}
        for name in frame_names:
            fid = frame_id(model, name)
            placement = data.oMf[fid]
            jac = np.array(pin.getFrameJacobian(model, data, fid, _LWA))
            drift = pin.getFrameClassicalAcceleration(model, data, fid, _LWA)
            frames[name] = FrameState(
                name=name,
                position=np.array(placement.translation),
                rotation=np.array(placement.rotation),
                velocity=jac @ v,
                jacobian=jac,
                drift=np.concatenate([drift.linear, drift.angular]),
            )
        return cls(
            model=model,
            q=q.copy(),
            v=v.copy(),
            mass=float(pin.computeTotalMass(model)),
            mass_matrix=mass_matrix,
            nonlinear=nonlinear,
            centroidal_map=centroidal_map,
            centroidal_drift=centroidal_drift,
            com=com,
            com_velocity=com_velocity,
            frames=frames,
        )
