"""Acceleration-level tasks in the shape of Pink/TSID tasks.

Each task has a task-space error ``e = x_ref - x`` (:meth:`Task.compute_error`), a Jacobian ``J``
with ``ẋ = J v`` (:meth:`Task.compute_jacobian`) and a drift ``J̇ v`` (:meth:`Task.compute_drift`).
A PD law turns these into a desired task acceleration

    a_des = a_ref + Kp e + Kd (ẋ_ref - J v)

and the task contributes the weighted least-squares term ``|| W^½ (J q̈ + J̇ v - a_des) ||²`` over
the joint accelerations (:meth:`Task.least_squares`). The QP builder sums these terms; tasks never
see the contact forces or the QP.

Targets are mutable (``set_target``) so one task object lives for the whole run and the
controller only updates its references each tick.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ljump.control.state import RobotState
from ljump.errors import ConfigError


@dataclass(frozen=True, eq=False)
class LeastSquaresTerm:
    """One weighted least-squares term ``sum_i w_i (A q̈ - b)_i²`` over the joint accelerations.

    Attributes:
        name: the task's name (for reports).
        matrix: ``A`` = task Jacobian, shape (m, nv).
        target: ``b`` = ``a_des - J̇ v``, shape (m,).
        weights: per-row weights ``w_i >= 0``, shape (m,).
    """

    name: str
    matrix: np.ndarray
    target: np.ndarray
    weights: np.ndarray

    def cost(self, qdd: np.ndarray) -> float:
        """Value of the term at joint accelerations ``qdd``."""
        r = self.matrix @ qdd - self.target
        return float(np.sum(self.weights * r * r))


def _as_row_weights(weight: float | Sequence[float] | np.ndarray, dim: int, name: str) -> np.ndarray:
    w = np.broadcast_to(np.asarray(weight, dtype=float), (dim,)).copy()
    if np.any(w < 0) or not np.all(np.isfinite(w)):
        raise ConfigError(f"task {name!r}: weights must be finite and >= 0, got {weight!r}")
    return w


class Task(ABC):
    """Base class: error, Jacobian and drift; turns them into a least-squares term.

    Args:
        name: identifies the term in QP reports.
        weight: scalar or per-row weight of the least-squares term.
        kp: position gain [1/s²] (scalar or per row).
        kd: velocity gain [1/s] (scalar or per row).
    """

    dim: int

    def __init__(
        self,
        name: str,
        weight: float | Sequence[float] | np.ndarray,
        kp: float | Sequence[float] | np.ndarray,
        kd: float | Sequence[float] | np.ndarray,
    ) -> None:
        self.name = name
        self.weight = _as_row_weights(weight, self.dim, name)
        self.kp = np.broadcast_to(np.asarray(kp, dtype=float), (self.dim,)).copy()
        self.kd = np.broadcast_to(np.asarray(kd, dtype=float), (self.dim,)).copy()

    @abstractmethod
    def compute_error(self, state: RobotState) -> np.ndarray:
        """Task-space error ``x_ref - x``, shape (dim,)."""

    @abstractmethod
    def compute_jacobian(self, state: RobotState) -> np.ndarray:
        """Task Jacobian ``J`` with ``ẋ = J v``, shape (dim, nv)."""

    @abstractmethod
    def compute_drift(self, state: RobotState) -> np.ndarray:
        """``J̇ v``, shape (dim,): the task acceleration at ``q̈ = 0``."""

    @abstractmethod
    def reference_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ẋ_ref, ẍ_ref)``, the feed-forward velocity and acceleration of the target."""

    def desired_acceleration(self, state: RobotState) -> np.ndarray:
        """PD + feed-forward task acceleration ``a_des``, shape (dim,)."""
        vel_ref, acc_ref = self.reference_rates()
        vel = self.compute_jacobian(state) @ state.v
        return acc_ref + self.kp * self.compute_error(state) + self.kd * (vel_ref - vel)

    def least_squares(self, state: RobotState) -> LeastSquaresTerm:
        """The weighted least-squares term of this task at ``state``."""
        jac = self.compute_jacobian(state)
        target = self.desired_acceleration(state) - self.compute_drift(state)
        return LeastSquaresTerm(self.name, jac, target, self.weight)


def _rotation_error(rotation_ref: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """World-axes rotation vector taking ``rotation`` to ``rotation_ref`` [rad]."""
    return np.array(pin.log3(rotation_ref @ rotation.T))


class CentroidalMomentumTask(Task):
    """Centroidal momentum rate: linear part from a CoM reference, angular part regulated.

    The six rows are ``ḣ = A_g q̈ + Ȧ_g v`` [N, N m]. Desired rates:

    - linear: ``m (p̈_ref + Kp (p_ref - p) + Kd (ṗ_ref - ṗ))``;
    - angular: ``k̇_ref + Kd_ang (k_ref - k)`` (angular momentum is not integrable, so it is
      regulated at the rate level only; ``kp`` of the angular rows is unused).

    ``compute_error`` returns ``[p_ref - p, k_ref - k]`` (m, kg m²/s).

    Args:
        weight_linear, weight_angular: row weights of the force and moment rows, applied to the
            rates divided by the total mass (so in 1/(m/s²)² and 1/(m²/s²)²).
        kp, kd: CoM gains [1/s²], [1/s].
        kd_angular: angular momentum regulation gain [1/s].
    """

    dim = 6

    def __init__(
        self,
        name: str = "centroidal",
        *,
        weight_linear: float = 1.0,
        weight_angular: float = 0.1,
        kp: float = 100.0,
        kd: float = 20.0,
        kd_angular: float = 10.0,
    ) -> None:
        weights = np.r_[np.full(3, weight_linear), np.full(3, weight_angular)]
        super().__init__(name, weights, np.r_[np.full(3, kp), np.zeros(3)], np.r_[np.full(3, kd), np.full(3, kd_angular)])
        self.com_ref = np.zeros(3)
        self.com_vel_ref = np.zeros(3)
        self.com_acc_ref = np.zeros(3)
        self.angular_ref = np.zeros(3)
        self.angular_rate_ref = np.zeros(3)

    def set_target(
        self,
        com: np.ndarray,
        com_velocity: np.ndarray | None = None,
        com_acceleration: np.ndarray | None = None,
        angular_momentum: np.ndarray | None = None,
        angular_momentum_rate: np.ndarray | None = None,
    ) -> None:
        """Set the CoM reference [m, m/s, m/s²] and the angular momentum target [kg m²/s(, /s)]."""
        self.com_ref = np.asarray(com, dtype=float).copy()
        self.com_vel_ref = np.zeros(3) if com_velocity is None else np.asarray(com_velocity, float).copy()
        self.com_acc_ref = np.zeros(3) if com_acceleration is None else np.asarray(com_acceleration, float).copy()
        self.angular_ref = np.zeros(3) if angular_momentum is None else np.asarray(angular_momentum, float).copy()
        self.angular_rate_ref = (
            np.zeros(3) if angular_momentum_rate is None else np.asarray(angular_momentum_rate, float).copy()
        )

    def compute_error(self, state: RobotState) -> np.ndarray:
        k = state.centroidal_momentum[3:]
        return np.concatenate((self.com_ref - state.com, self.angular_ref - k))

    def compute_jacobian(self, state: RobotState) -> np.ndarray:
        return state.centroidal_map

    def compute_drift(self, state: RobotState) -> np.ndarray:
        return state.centroidal_drift

    def reference_rates(self) -> tuple[np.ndarray, np.ndarray]:
        # Unused by desired_acceleration (overridden); kept for the Task contract.
        return (np.concatenate((self.com_vel_ref, self.angular_ref)),
                np.concatenate((self.com_acc_ref, self.angular_rate_ref)))

    def least_squares(self, state: RobotState) -> LeastSquaresTerm:
        # Weights apply to the momentum rate divided by the mass (m/s² for the linear rows), so
        # they are comparable with the acceleration-level tasks whatever the robot's mass.
        term = super().least_squares(state)
        return LeastSquaresTerm(term.name, term.matrix, term.target, term.weights / state.mass**2)

    def desired_acceleration(self, state: RobotState) -> np.ndarray:
        m = state.mass
        e = self.compute_error(state)
        lin = m * (self.com_acc_ref + self.kp[:3] * e[:3] + self.kd[:3] * (self.com_vel_ref - state.com_velocity))
        ang = self.angular_rate_ref + self.kd[3:] * e[3:]
        return np.concatenate((lin, ang))


class FramePoseTask(Task):
    """6-D pose of an operational frame (feet): position and orientation in world axes.

    Rows: ``[linear (3); angular (3)]`` of the frame in ``LOCAL_WORLD_ALIGNED`` axes.
    Error: ``[p_ref - p, log3(R_ref Rᵀ)]`` [m, rad].
    """

    dim = 6

    def __init__(
        self,
        frame: str,
        name: str | None = None,
        *,
        weight: float | Sequence[float] = 10.0,
        kp: float | Sequence[float] = 400.0,
        kd: float | Sequence[float] = 40.0,
    ) -> None:
        super().__init__(name or f"pose_{frame}", weight, kp, kd)
        self.frame = frame
        self.position_ref = np.zeros(3)
        self.rotation_ref = np.eye(3)
        self.velocity_ref = np.zeros(6)
        self.acceleration_ref = np.zeros(6)

    def set_target(
        self,
        position: np.ndarray,
        rotation: np.ndarray | None = None,
        velocity: np.ndarray | None = None,
        acceleration: np.ndarray | None = None,
    ) -> None:
        """Target pose [m] / world_R_frame, twist ``[v; ω]`` [m/s, rad/s] and its rate."""
        self.position_ref = np.asarray(position, dtype=float).copy()
        self.rotation_ref = np.eye(3) if rotation is None else np.asarray(rotation, float).copy()
        self.velocity_ref = np.zeros(6) if velocity is None else np.asarray(velocity, float).copy()
        self.acceleration_ref = np.zeros(6) if acceleration is None else np.asarray(acceleration, float).copy()

    def compute_error(self, state: RobotState) -> np.ndarray:
        fs = state.frame(self.frame)
        return np.concatenate((self.position_ref - fs.position, _rotation_error(self.rotation_ref, fs.rotation)))

    def compute_jacobian(self, state: RobotState) -> np.ndarray:
        return state.frame(self.frame).jacobian

    def compute_drift(self, state: RobotState) -> np.ndarray:
        return state.frame(self.frame).drift

    def reference_rates(self) -> tuple[np.ndarray, np.ndarray]:
        return self.velocity_ref, self.acceleration_ref


class OrientationTask(Task):
    """Orientation of a frame (torso) in world axes; error ``log3(R_ref Rᵀ)`` [rad]."""

    dim = 3

    def __init__(
        self,
        frame: str,
        name: str | None = None,
        *,
        weight: float | Sequence[float] = 1.0,
        kp: float | Sequence[float] = 100.0,
        kd: float | Sequence[float] = 20.0,
    ) -> None:
        super().__init__(name or f"orientation_{frame}", weight, kp, kd)
        self.frame = frame
        self.rotation_ref = np.eye(3)
        self.angular_velocity_ref = np.zeros(3)
        self.angular_acceleration_ref = np.zeros(3)

    def set_target(
        self,
        rotation: np.ndarray,
        angular_velocity: np.ndarray | None = None,
        angular_acceleration: np.ndarray | None = None,
    ) -> None:
        """Target world_R_frame, angular velocity [rad/s] and acceleration [rad/s²]."""
        self.rotation_ref = np.asarray(rotation, dtype=float).copy()
        self.angular_velocity_ref = np.zeros(3) if angular_velocity is None else np.asarray(angular_velocity, float).copy()
        self.angular_acceleration_ref = (
            np.zeros(3) if angular_acceleration is None else np.asarray(angular_acceleration, float).copy()
        )

    def compute_error(self, state: RobotState) -> np.ndarray:
        return _rotation_error(self.rotation_ref, state.frame(self.frame).rotation)

    def compute_jacobian(self, state: RobotState) -> np.ndarray:
        return state.frame(self.frame).jacobian[3:]

    def compute_drift(self, state: RobotState) -> np.ndarray:
        return state.frame(self.frame).drift[3:]

    def reference_rates(self) -> tuple[np.ndarray, np.ndarray]:
        return self.angular_velocity_ref, self.angular_acceleration_ref


def _joint_indices(model: pin.Model, joint_names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """(idx_q, idx_v) of one-dof joints; raises :class:`ConfigError` on unknown/multi-dof joints."""
    iq, iv = [], []
    for jn in joint_names:
        if not model.existJointName(jn):
            raise ConfigError(f"joint {jn!r} is not in the model")
        joint = model.joints[model.getJointId(jn)]
        if joint.nq != 1 or joint.nv != 1:
            raise ConfigError(f"joint {jn!r} is not a one-dof joint (nq={joint.nq}, nv={joint.nv})")
        iq.append(joint.idx_q)
        iv.append(joint.idx_v)
    return np.array(iq, dtype=int), np.array(iv, dtype=int)


class PostureTask(Task):
    """Joint-space targets for a set of one-dof joints; error ``q_ref - q`` [rad].

    Used with a small weight as the regulariser that fixes the null space of the other tasks,
    and (with a lower weight, time-varying target) for arm swing.
    """

    def __init__(
        self,
        model: pin.Model,
        joint_names: Sequence[str],
        name: str = "posture",
        *,
        weight: float | Sequence[float] = 1e-2,
        kp: float | Sequence[float] = 100.0,
        kd: float | Sequence[float] = 20.0,
    ) -> None:
        self.joint_names = tuple(joint_names)
        self.dim = len(self.joint_names)
        self.idx_q, self.idx_v = _joint_indices(model, self.joint_names)
        super().__init__(name, weight, kp, kd)
        self._selection = np.zeros((self.dim, model.nv))
        self._selection[np.arange(self.dim), self.idx_v] = 1.0
        self.q_ref = np.zeros(self.dim)
        self.v_ref = np.zeros(self.dim)
        self.a_ref = np.zeros(self.dim)

    def set_target(
        self, q_ref: np.ndarray, v_ref: np.ndarray | None = None, a_ref: np.ndarray | None = None
    ) -> None:
        """Joint targets [rad], rates [rad/s] and accelerations [rad/s²], in ``joint_names`` order."""
        self.q_ref = np.asarray(q_ref, dtype=float).reshape(self.dim).copy()
        self.v_ref = np.zeros(self.dim) if v_ref is None else np.asarray(v_ref, float).reshape(self.dim).copy()
        self.a_ref = np.zeros(self.dim) if a_ref is None else np.asarray(a_ref, float).reshape(self.dim).copy()

    def set_target_from_configuration(self, q: np.ndarray) -> None:
        """Take the targets of this task's joints from a full configuration vector (nq,)."""
        self.set_target(np.asarray(q, dtype=float)[self.idx_q])

    def compute_error(self, state: RobotState) -> np.ndarray:
        return self.q_ref - state.q[self.idx_q]

    def compute_jacobian(self, state: RobotState) -> np.ndarray:
        return self._selection

    def compute_drift(self, state: RobotState) -> np.ndarray:
        return np.zeros(self.dim)

    def reference_rates(self) -> tuple[np.ndarray, np.ndarray]:
        return self.v_ref, self.a_ref


def arm_swing_task(
    model: pin.Model,
    joint_names: Sequence[str],
    *,
    weight: float = 1e-3,
    kp: float = 50.0,
    kd: float = 10.0,
) -> PostureTask:
    """A low-weight :class:`PostureTask` on the arm joints whose target follows the opposite leg.

    The weight is kept below the momentum task's so that, as in the paper (Section IV), the
    momentum controller may override the arm targets to keep balance.
    """
    return PostureTask(model, joint_names, name="arm_swing", weight=weight, kp=kp, kd=kd)
