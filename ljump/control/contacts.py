"""Rigid foot contacts for the whole-body QP, as objects that are added and removed (TSID style).

A :class:`FootContact` is a flat foot touching horizontal ground through ``k`` corner points
(four for the humanoid's soles). Each point carries a 3-D force in world axes; the QP's decision
vector holds ``3 k`` numbers per active contact. The contact contributes

- the friction pyramid of every point: ``|f_t · t_j| <= mu_eff f_z`` for ``facets`` tangent
  directions ``t_j`` (inscribed in the Coulomb cone: ``mu_eff = mu cos(pi / facets)``), and
  ``f_z >= min_point_force`` (unilateral);
- optional bounds on the foot's total normal force;
- the rigid-contact motion constraint ``J q̈ + J̇ v = -Kd J v`` on the sole frame's 6-D
  acceleration (the damping term bleeds off any slip velocity instead of letting it integrate).

A :class:`ToeContact` is the same foot rolled onto its toe line (heel raised, as at push-off):
only the toe points carry force, and the motion constraint leaves the foot free to pitch about
the sole's y axis (5 rows instead of 6).

The ground normal is world +z; the sim's floor is flat.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ljump.control.state import RobotState
from ljump.errors import ConfigError


@dataclass(frozen=True, eq=False)
class FrictionConstraints:
    """Rows ``lower <= C f <= upper`` over one contact's stacked point forces (3 k,)."""

    matrix: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


class FootContact:
    """A flat foot contact through corner points fixed in the sole frame.

    Args:
        name: contact name (e.g. ``"left"``); unique within a :class:`ContactSet`.
        frame: Pinocchio frame of the sole (``LOCAL_WORLD_ALIGNED`` Jacobians are used).
        points: corner points in the sole frame [m], shape (k, 3).
        mu: Coulomb friction coefficient of the ground (from the simulator model).
        facets: number of pyramid facets (>= 4).
        min_normal_force, max_normal_force: bounds on the total normal force of the foot [N].
        min_point_force: lower bound of each point's normal force [N] (0: unilateral).
        motion_damping: ``Kd`` of the rigid-contact constraint [1/s].
    """

    def __init__(
        self,
        name: str,
        frame: str,
        points: np.ndarray,
        mu: float,
        *,
        facets: int = 4,
        min_normal_force: float = 0.0,
        max_normal_force: float = np.inf,
        min_point_force: float = 0.0,
        motion_damping: float = 10.0,
    ) -> None:
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 1:
            raise ConfigError(f"contact {name!r}: points must have shape (k, 3), got {points.shape}")
        if not mu > 0:
            raise ConfigError(f"contact {name!r}: mu must be > 0, got {mu}")
        if facets < 4:
            raise ConfigError(f"contact {name!r}: facets must be >= 4, got {facets}")
        if not min_normal_force <= max_normal_force:
            raise ConfigError(
                f"contact {name!r}: min_normal_force {min_normal_force} > max_normal_force {max_normal_force}"
            )
        self.name = name
        self.frame = frame
        self.points = points
        self.mu = float(mu)
        self.facets = int(facets)
        self.min_normal_force = float(min_normal_force)
        self.max_normal_force = float(max_normal_force)
        self.min_point_force = float(min_point_force)
        self.motion_damping = float(motion_damping)

    @property
    def n_points(self) -> int:
        """Number of corner points ``k``."""
        return int(self.points.shape[0])

    @property
    def n_forces(self) -> int:
        """Number of force unknowns ``3 k`` of this contact in the QP."""
        return 3 * self.n_points

    def point_offsets(self, state: RobotState) -> np.ndarray:
        """Corner points minus the sole origin, in world axes [m], shape (k, 3)."""
        return self.points @ state.frame(self.frame).rotation.T

    def point_positions(self, state: RobotState) -> np.ndarray:
        """Corner points in the world [m], shape (k, 3)."""
        return state.frame(self.frame).position + self.point_offsets(state)

    def force_jacobian(self, state: RobotState) -> np.ndarray:
        """Stacked point Jacobians ``J_c`` (3 k, nv): generalized force of the points = ``J_cᵀ f``."""
        fs = state.frame(self.frame)
        jl, ja = fs.jacobian[:3], fs.jacobian[3:]
        # v_point = v_origin + ω × r = v_origin - [r]× ω
        return np.vstack([jl - _skew(r) @ ja for r in self.point_offsets(state)])

    def wrench(self, state: RobotState, forces: np.ndarray) -> np.ndarray:
        """Total wrench ``[f; τ]`` of the point forces about the sole origin, world axes [N, N m]."""
        f = np.asarray(forces, dtype=float).reshape(self.n_points, 3)
        r = self.point_offsets(state)
        return np.concatenate((f.sum(axis=0), np.cross(r, f).sum(axis=0)))

    def friction_constraints(self) -> FrictionConstraints:
        """Pyramid, unilateral and total-normal-force rows over this contact's forces."""
        mu_eff = self.mu * np.cos(np.pi / self.facets)
        angles = 2.0 * np.pi * np.arange(self.facets) / self.facets
        # One point: rows t_j · f_t - mu_eff f_z <= 0, and f_z >= min_point_force.
        block = np.zeros((self.facets + 1, 3))
        block[: self.facets, 0] = np.cos(angles)
        block[: self.facets, 1] = np.sin(angles)
        block[: self.facets, 2] = -mu_eff
        block[self.facets, 2] = 1.0
        k = self.n_points
        rows = [np.kron(np.eye(k), block)]
        lower = [np.tile(np.r_[np.full(self.facets, -np.inf), self.min_point_force], k)]
        upper = [np.tile(np.r_[np.zeros(self.facets), np.inf], k)]
        if self.min_normal_force > 0.0 or np.isfinite(self.max_normal_force):
            total = np.zeros((1, 3 * k))
            total[0, 2::3] = 1.0
            rows.append(total)
            lower.append(np.array([self.min_normal_force]))
            upper.append(np.array([self.max_normal_force]))
        return FrictionConstraints(np.vstack(rows), np.concatenate(lower), np.concatenate(upper))

    def motion_constraint(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """``(J, rhs)`` of the rigid-contact rows ``J q̈ = rhs`` (6 rows)."""
        fs = state.frame(self.frame)
        return fs.jacobian, -fs.drift - self.motion_damping * fs.velocity


class ToeContact(FootContact):
    """A foot on its toe line: the points of largest sole-frame x of a flat contact.

    The rows keep the toe line's midpoint fixed (3) and the sole's roll and yaw rates at zero
    (the angular rates about the sole's x and z axes, 2); the pitch about the toe line is free,
    so the heel can rise while the ankle stays inside its range.
    """

    @classmethod
    def from_flat(cls, flat: FootContact, tolerance: float = 1e-6) -> ToeContact:
        """The toe line of ``flat``: its points within ``tolerance`` [m] of the largest x."""
        x = flat.points[:, 0]
        toes = flat.points[x >= x.max() - tolerance]
        return cls(
            flat.name, flat.frame, toes, flat.mu, facets=flat.facets,
            min_normal_force=flat.min_normal_force, max_normal_force=flat.max_normal_force,
            min_point_force=flat.min_point_force, motion_damping=flat.motion_damping,
        )

    def motion_constraint(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """``(J, rhs)`` of the toe-line rows ``J q̈ = rhs`` (5 rows)."""
        fs = state.frame(self.frame)
        r = self.points.mean(axis=0) @ fs.rotation.T  # toe-line midpoint - sole origin, world
        jl, ja = fs.jacobian[:3], fs.jacobian[3:]
        vl, w = fs.velocity[:3], fs.velocity[3:]
        dl, da = fs.drift[:3], fs.drift[3:]
        # Classical acceleration of a body point: a_o + alpha x r + w x (w x r).
        j_point = jl - _skew(r) @ ja
        drift_point = dl + np.cross(da, r) + np.cross(w, np.cross(w, r))
        v_point = vl + np.cross(w, r)
        axes = fs.rotation[:, [0, 2]].T  # the sole's x (roll) and z (yaw) axes, world
        jac = np.vstack([j_point, axes @ ja])
        rhs = np.concatenate((-drift_point - self.motion_damping * v_point, -(axes @ da) - self.motion_damping * (axes @ w)))
        return jac, rhs


class ContactSet:
    """The active contacts, in insertion order (which fixes their force slots in the QP)."""

    def __init__(self) -> None:
        self._contacts: dict[str, FootContact] = {}

    def add(self, contact: FootContact) -> None:
        """Activate ``contact``; re-adding a contact of the same name replaces it."""
        self._contacts[contact.name] = contact

    def remove(self, name: str) -> None:
        """Deactivate the contact ``name`` (no-op if it is not active)."""
        self._contacts.pop(name, None)

    def clear(self) -> None:
        """Deactivate all contacts (flight)."""
        self._contacts.clear()

    def __contains__(self, name: object) -> bool:
        return name in self._contacts

    def __iter__(self) -> Iterator[FootContact]:
        return iter(list(self._contacts.values()))

    def __len__(self) -> int:
        return len(self._contacts)

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the active contacts in slot order."""
        return tuple(self._contacts)

    @property
    def n_forces(self) -> int:
        """Total number of force unknowns of the active contacts."""
        return sum(c.n_forces for c in self._contacts.values())
