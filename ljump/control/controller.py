"""The per-tick whole-body controller: state -> tasks from references -> QP -> joint torques.

One :class:`WholeBodyController` lives for a whole run. Each tick:

1. :meth:`WholeBodyController.measure_mujoco` converts the simulator's ``(qpos, qvel)`` with
   :func:`ljump.control.robot.mujoco_to_pinocchio` and :meth:`WholeBodyController.measure`
   turns ``(q, v)`` into a :class:`~ljump.control.state.RobotState` (all kinematics once);
2. the caller (a scenario / state machine) turns time and that state into a
   :class:`ControlReference`: CoM reference, which feet are in stance, swing-foot targets;
3. :meth:`WholeBodyController.solve` switches contacts as objects, updates the task targets,
   builds the QP (:func:`~ljump.control.qp.build_qp`), solves it with the one warm-started
   :class:`~ljump.control.qp.QpSolver` and returns torques clipped to the limits.

A failed QP never raises. It is first answered by a recovery QP: the same tasks and rigid
contacts, with the joint-range rows softened by penalised slacks (the conflict between a range
bound and the torque limits is what makes the rigid QP infeasible in running), solved cold. Only
when that fails too are the
last good torques replayed with a decay for a few ticks, then a joint PD towards the nominal
posture takes over. Recoveries and failures are counted; failures are logged.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from ljump.control.contacts import ContactSet, FootContact, ToeContact
from ljump.control.qp import LIMIT_HORIZON, N_BASE, QpProblem, QpSolution, QpSolver, build_qp
from ljump.control.robot import mujoco_to_pinocchio
from ljump.control.state import RobotState
from ljump.control.tasks import (
    CentroidalMomentumTask,
    FramePoseTask,
    OrientationTask,
    PostureTask,
    Task,
    arm_swing_task,
)
from ljump.errors import ConfigError

_LOG = logging.getLogger(__name__)

TORQUE_DECIMALS = 4  # [N m] resolution of the commanded torques (see WholeBodyController.solve)


@dataclass(frozen=True, eq=False)
class ControllerRobot:
    """What the controller must know about the robot (built from the MJCF by the sim bridge).

    Attributes:
        model: Pinocchio model with a free-flyer root.
        feet: contact name -> sole frame name (e.g. ``{"left": "left_foot", ...}``).
        foot_points: contact name -> corner points in the sole frame [m], shape (k, 3).
        mu: ground friction coefficient.
        torso_frame: frame whose orientation is regulated upright.
        pelvis_frame: floating-base frame, also regulated upright: with both feet fixed the
            pelvis orientation is otherwise only weakly set (through the waist posture).
        torque_limits: |τ| per actuated dof [N m], Pinocchio v order, shape (nv - 6,).
        posture_joints: joints of the posture regulariser (legs and waist).
        arm_joints: joints of the low-weight arm-swing task.
        q_nominal: nominal standing configuration (posture targets), shape (nq,).
        joint_damping: passive viscous damping per dof [N m s/rad], shape (nv,) or ``None``.
        joint_limits: ``(lower, upper)`` of the actuated joints [rad], Pinocchio order, each
            (nv - 6,), already shrunk by a safety margin; ``None``: unlimited.
        toe_off: contact name -> (actuated index of that foot's ankle pitch, its dorsiflexion
            bound [rad]) for the feet that may roll onto their toes (see
            :attr:`ControllerGains.toe_off_margin`); ``None``: flat feet only.
    """

    model: pin.Model
    feet: Mapping[str, str]
    foot_points: Mapping[str, np.ndarray]
    mu: float
    torso_frame: str
    pelvis_frame: str
    torque_limits: np.ndarray
    posture_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    q_nominal: np.ndarray
    joint_damping: np.ndarray | None = None
    joint_limits: tuple[np.ndarray, np.ndarray] | None = None
    toe_off: Mapping[str, tuple[int, float]] | None = None


@dataclass(frozen=True)
class ControllerGains:
    """Task weights and gains (weights are relative; accelerations in m/s² or rad/s²).

    The centroidal task dominates, feet next, then torso; posture and arms only shape the null
    space, with arm weights lowest so the momentum task can use the arms (paper Section IV).
    """

    com_kp: float = 150.0  # CoM position gain [1/s²]
    com_kd: float = 25.0  # CoM velocity gain [1/s]
    angular_kd: float = 10.0  # angular momentum regulation [1/s]
    weight_com: float = 10.0
    weight_angular: float = 2.0
    weight_flight_linear: float = 0.0  # no force is available in flight: don't ask for it
    swing_kp: float = 1600.0
    swing_kd: float = 80.0
    weight_swing: float = 10.0
    # Swing-foot weight factor while another foot is in stance: the swing leg's hip torque
    # reacts on the pelvis, and at full weight the QP pays for the swing with the stance's CoM
    # force and angular momentum (push-off at 6 m/s: ~400 N of forward force and ~300 N m).
    stance_swing_scale: float = 1.0
    torso_kp: float = 150.0
    torso_kd: float = 25.0
    weight_torso: float = 2.0
    weight_pelvis: float = 0.2
    flight_orientation_scale: float = 0.1  # torso/pelvis weights are multiplied by this in flight
    posture_kp: float = 60.0
    posture_kd: float = 15.0
    weight_posture: float = 1e-3
    arm_kp: float = 60.0
    arm_kd: float = 15.0
    weight_arm: float = 0.01
    contact_damping: float = 20.0  # Kd of the rigid-contact rows [1/s]
    min_normal_force: float = 5.0  # per stance foot, keeps the foot loaded [N]
    # Weight of the joint-range slacks in the recovery QP [1/(rad/s²)²]; None: no recovery QP.
    recovery_limit_weight: float | None = 1e2
    # Toe-off: a flat stance foot rolls onto its toes (ToeContact; the ankle's dorsiflexion
    # bound back in the QP, at the angle it has then if past it) once its ankle pitch, now and
    # predicted LIMIT_HORIZON ahead, is within this of the QP's bound [rad] (negative: past it;
    # the bound sits 0.05 inside MuJoCo's stop, so -0.05 rolls at the stop). None: flat feet,
    # and late in every running stance MuJoCo's stop holds the leaning shank with up to ~750
    # N m that the QP does not plan. Jittered 6-s runs (examples/05 --toe-off): -0.05
    # completed 28 of 32 (flat: 26) with a median stop impulse of 79 instead of 183 N m s per
    # run; 0.0 completed 4 of 8; +0.04 fell (rolling under the full load saturates the ankle's
    # 450 N m). Off by default: the run-jump-run is tuned on flat feet and completed 0 of 32
    # with toe-off at -0.05.
    toe_off_margin: float | None = None
    fallback_ticks: int = 20  # ticks of decayed last-good torques before the PD fallback
    fallback_decay: float = 0.9
    fallback_kp: float = 200.0  # PD fallback on the actuated joints [N m/rad]
    fallback_kd: float = 10.0  # [N m s/rad]


@dataclass(frozen=True)
class FootTarget:
    """A swing-foot target: sole position [m], orientation, twist ``[v; ω]`` and its rate."""

    position: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(6))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(6))


@dataclass(frozen=True)
class ControlReference:
    """What the controller should do at one tick.

    Attributes:
        com, com_velocity, com_acceleration: CoM reference [m, m/s, m/s²], world.
        stance: contact names of the feet in stance (rigid contacts).
        foot_targets: targets of the swing feet (feet not in ``stance``); a swing foot without a
            target holds its current pose.
        angular_momentum: centroidal angular momentum target [kg m²/s] (default 0).
        arm_targets: joint targets of the arm joints [rad] (default: nominal posture).
        toe_off: a stance foot may roll onto its toes this tick (with
            :attr:`ControllerGains.toe_off_margin` set); ``False`` keeps a flat foot flat. A
            foot already on its toes stays there until it leaves stance.
        toe_off_shift: added to :attr:`ControllerGains.toe_off_margin` this tick [rad]
            (negative: the foot rolls only further past the ankle's bound, later in the stance).
    """

    com: np.ndarray
    com_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    com_acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    stance: frozenset[str] = frozenset({"left", "right"})
    foot_targets: Mapping[str, FootTarget] = field(default_factory=dict)
    angular_momentum: np.ndarray | None = None
    arm_targets: np.ndarray | None = None
    toe_off: bool = True
    toe_off_shift: float = 0.0


@dataclass(frozen=True, eq=False)
class ControlOutput:
    """Result of one tick.

    Attributes:
        tau: actuated joint torques [N m], Pinocchio v order, clipped to the limits (nv - 6,).
        qp_ok: the QP solved; otherwise ``tau`` is a fallback.
        status: solver status or fallback description.
        forces: per stance foot, point forces of the QP [N] (k, 3) (empty on failure).
        qdd: planned joint accelerations (nv,) (NaN on failure).
        timing_ms: wall time of the tick's parts [ms]: ``state``, ``build``, ``solve``, ``total``.
        recovered: the rigid QP was infeasible and the recovery QP (joint ranges softened)
            gave ``tau`` (see the module docstring).
    """

    tau: np.ndarray
    qp_ok: bool
    status: str
    forces: Mapping[str, np.ndarray]
    qdd: np.ndarray
    timing_ms: Mapping[str, float]
    recovered: bool = False


class WholeBodyController:
    """Task-space whole-body controller over a ProxSuite QP (one warm-started QP object)."""

    def __init__(self, robot: ControllerRobot, gains: ControllerGains | None = None) -> None:
        self.robot = robot
        self.gains = gains or ControllerGains()
        g = self.gains
        model = robot.model
        if robot.torque_limits.shape != (model.nv - N_BASE,):
            raise ConfigError(f"torque_limits must have shape ({model.nv - N_BASE},)")
        self._data = model.createData()
        self._frames = (*robot.feet.values(), robot.torso_frame, robot.pelvis_frame)
        self.contacts = ContactSet()
        self._foot_contacts = {
            name: FootContact(
                name,
                frame,
                robot.foot_points[name],
                robot.mu,
                min_normal_force=g.min_normal_force,
                motion_damping=g.contact_damping,
            )
            for name, frame in robot.feet.items()
        }
        self.centroidal = CentroidalMomentumTask(
            weight_linear=g.weight_com,
            weight_angular=g.weight_angular,
            kp=g.com_kp,
            kd=g.com_kd,
            kd_angular=g.angular_kd,
        )
        self.swing = {
            name: FramePoseTask(frame, f"swing_{name}", weight=g.weight_swing, kp=g.swing_kp, kd=g.swing_kd)
            for name, frame in robot.feet.items()
        }
        self.torso = OrientationTask(
            robot.torso_frame, "torso", weight=g.weight_torso, kp=g.torso_kp, kd=g.torso_kd
        )
        self.pelvis = OrientationTask(
            robot.pelvis_frame, "pelvis", weight=g.weight_pelvis, kp=g.torso_kp, kd=g.torso_kd
        )
        self.posture = PostureTask(
            model, robot.posture_joints, weight=g.weight_posture, kp=g.posture_kp, kd=g.posture_kd
        )
        self.posture.set_target_from_configuration(robot.q_nominal)
        self.arms = arm_swing_task(model, robot.arm_joints, weight=g.weight_arm, kp=g.arm_kp, kd=g.arm_kd)
        self._arm_nominal = np.asarray(robot.q_nominal)[self.arms.idx_q]
        self.arms.set_target(self._arm_nominal)
        self.solver = QpSolver()
        self.recovery_solver = QpSolver()  # its own object: the recovery QP has other dimensions
        self.recoveries = 0  # ticks answered by the recovery QP
        self._last_tau: np.ndarray | None = None
        self._failure_streak = 0
        self.qp_failures = 0
        self.ticks = 0
        self._swing_hold: dict[str, FootTarget] = {}
        self._toe_off: dict[str, float] = {}  # stance feet on their toe line -> their ankle bound [rad]
        self._swing_weights: dict[str, np.ndarray] | None = None  # read at the first tick

    # -- per tick ---------------------------------------------------------------------------

    def measure(self, q: np.ndarray, v: np.ndarray) -> RobotState:
        """All kinematics/dynamics of this tick (Pinocchio ``q`` (nq,), ``v`` (nv,))."""
        return RobotState.compute(
            self.robot.model, self._data, q, v, self._frames, joint_damping=self.robot.joint_damping
        )

    def measure_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> RobotState:
        """:meth:`measure` from a MuJoCo state (free-joint conventions converted by
        :func:`ljump.control.robot.mujoco_to_pinocchio`)."""
        q, v = mujoco_to_pinocchio(qpos, qvel)
        return self.measure(q, v)

    def set_stance(self, stance: Sequence[str] | frozenset[str], state: RobotState | None = None) -> None:
        """Add/remove foot contacts so that exactly ``stance`` is active.

        A foot that leaves stance gets a hold target at its current pose (if ``state`` given),
        used until the reference supplies a swing target.
        """
        for name in self._foot_contacts:
            if name in stance and name not in self.contacts:
                self.contacts.add(self._foot_contacts[name])
            elif name not in stance and name in self.contacts:
                self.contacts.remove(name)
                self._toe_off.pop(name, None)
                if state is not None:
                    fs = state.frame(self.robot.feet[name])
                    self._swing_hold[name] = FootTarget(fs.position.copy(), fs.rotation.copy())
        unknown = set(stance) - set(self._foot_contacts)
        if unknown:
            raise ConfigError(f"unknown stance feet {sorted(unknown)}; known: {sorted(self._foot_contacts)}")

    @property
    def toe_off(self) -> frozenset[str]:
        """The stance feet on their toe line this tick."""
        return frozenset(self._toe_off)

    def update_toe_off(self, state: RobotState, shift: float = 0.0) -> None:
        """Roll a flat stance foot onto its toes when its ankle nears the dorsiflexion bound.

        The switch lasts until the foot leaves stance. The test uses the QP's own joint-range
        prediction (``q + v h`` with ``h = LIMIT_HORIZON``); from then on the ankle's range row
        (:meth:`joint_limits`) holds the shank and the foot pitches about its toe line.
        ``shift`` [rad] is added to the gains' margin (:attr:`ControlReference.toe_off_shift`).
        """
        if self.gains.toe_off_margin is None or not self.robot.toe_off:
            return
        margin = self.gains.toe_off_margin + shift
        na = state.nv - N_BASE
        qa, va = state.q[state.model.nq - na :], state.v[N_BASE:]
        for name, (idx, lower) in self.robot.toe_off.items():
            if name in self._toe_off or name not in self.contacts:
                continue
            # Both now and predicted: at touchdown the foot slaps flat with the ankle turning
            # at up to ~10 rad/s far from its bound, which the prediction alone mistakes.
            if qa[idx] <= lower + margin and qa[idx] + va[idx] * LIMIT_HORIZON <= lower + margin:
                # A foot that rolls with its ankle already past the bound keeps that angle as
                # its bound: asked back inside at once, the heel kicks up.
                self._toe_off[name] = min(lower, float(qa[idx]))
                self.contacts.add(ToeContact.from_flat(self._foot_contacts[name]))

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The QP's joint ranges this tick: the robot's, with the dorsiflexion bound of every
        foot on its toes put back (a flat foot may have it freed, see :attr:`ControllerRobot.toe_off`)."""
        limits = self.robot.joint_limits
        if limits is None or not self._toe_off or not self.robot.toe_off:
            return limits
        lo = np.array(limits[0], dtype=float)
        for name, bound in self._toe_off.items():
            lo[self.robot.toe_off[name][0]] = bound
        return lo, limits[1]

    def active_tasks(self, reference: ControlReference) -> list[Task]:
        """The tasks of this tick with their targets set from ``reference``."""
        g = self.gains
        in_flight = len(self.contacts) == 0
        self.centroidal.weight[:3] = g.weight_flight_linear if in_flight else g.weight_com
        # In flight the body orientation is mostly set by the (conserved) angular momentum;
        # insisting on it would stop the legs from retracting, so the feet win there.
        scale = g.flight_orientation_scale if in_flight else 1.0
        self.torso.weight[:] = g.weight_torso * scale
        self.pelvis.weight[:] = g.weight_pelvis * scale
        if self._swing_weights is None:  # the swing tasks' own weights, as set up by the caller
            self._swing_weights = {name: task.weight.copy() for name, task in self.swing.items()}
        swing_scale = 1.0 if in_flight else g.stance_swing_scale
        for name, task in self.swing.items():
            task.weight[:] = self._swing_weights[name] * swing_scale
        self.centroidal.set_target(
            reference.com, reference.com_velocity, reference.com_acceleration, reference.angular_momentum
        )
        tasks: list[Task] = [self.centroidal, self.torso, self.pelvis, self.posture, self.arms]
        for name, task in self.swing.items():
            if name in self.contacts:
                continue
            target = reference.foot_targets.get(name) or self._swing_hold.get(name)
            if target is None:
                continue
            task.set_target(target.position, target.rotation, target.velocity, target.acceleration)
            tasks.append(task)
        self.arms.set_target(self._arm_nominal if reference.arm_targets is None else reference.arm_targets)
        return tasks

    def solve(self, state: RobotState, reference: ControlReference, *, state_ms: float = 0.0) -> ControlOutput:
        """Torques for this tick; never raises on a QP failure (see module docstring)."""
        t0 = time.perf_counter()
        self.ticks += 1
        self.set_stance(reference.stance, state)
        if reference.toe_off:
            self.update_toe_off(state, reference.toe_off_shift)
        tasks = self.active_tasks(reference)
        joint_limits = self.joint_limits()

        def build(range_slack_weight: float | None) -> QpProblem:
            return build_qp(state, tasks, self.contacts, torque_limits=self.robot.torque_limits,
                            joint_limits=joint_limits, joint_limit_slack_weight=range_slack_weight)

        problem = build(None)
        t1 = time.perf_counter()
        sol = self.solver.solve(problem)
        recovered = False
        if not sol.ok and self.gains.recovery_limit_weight is not None:
            problem = build(self.gains.recovery_limit_weight)
            sol = self.solver_recovery(problem)
            recovered = sol.ok
        t2 = time.perf_counter()
        limits = self.robot.torque_limits
        if sol.ok:
            # Rounded to 0.1 mN m: ProxSuite's vectorised builds solve to last bits (~1e-13)
            # that differ between processes, and a running robot amplifies them until two runs
            # of one command part ways. The rounding absorbed most of it; the portable build
            # (ljump.control.proxqp_backend) removes the cause. The rounding stays, as every
            # measured run had it (tests/test_sim_reproducible.py).
            tau = np.round(np.clip(problem.torques(sol.x), -limits, limits), TORQUE_DECIMALS)
            self._last_tau = tau
            self._failure_streak = 0
            out_status, forces, qdd = sol.status, problem.forces(sol.x), problem.accelerations(sol.x)
        else:
            tau = self.fallback_torques(state)
            out_status, forces, qdd = f"fallback after {sol.status}", {}, np.full(state.nv, np.nan)
        t3 = time.perf_counter()
        timing = {
            "state": state_ms,
            "build": (t1 - t0) * 1e3,
            "solve": (t2 - t1) * 1e3,
            "total": state_ms + (t3 - t0) * 1e3,
        }
        return ControlOutput(tau, sol.ok, out_status, forces, qdd, timing, recovered)

    def step(
        self, q: np.ndarray, v: np.ndarray, reference_fn: Callable[[RobotState], ControlReference]
    ) -> tuple[RobotState, ControlOutput]:
        """``measure`` + ``reference_fn(state) -> ControlReference`` + ``solve``, timed."""
        t0 = time.perf_counter()
        state = self.measure(q, v)
        state_ms = (time.perf_counter() - t0) * 1e3
        reference = reference_fn(state)
        return state, self.solve(state, reference, state_ms=state_ms)

    # -- failure handling -------------------------------------------------------------------

    def solver_recovery(self, problem: QpProblem) -> QpSolution:
        """Solve the recovery QP (cold: its last solution is usually many ticks old)."""
        sol = self.recovery_solver.solve(problem, cold=True)
        if sol.ok:
            self.recoveries += 1
            return replace(sol, status=f"recovered after infeasible rigid QP ({sol.status})")
        return sol

    def fallback_torques(self, state: RobotState) -> np.ndarray:
        """Torques used when the QP failed; counts and logs the failure.

        For ``fallback_ticks`` consecutive failures the last good torques are replayed with a
        geometric decay (a single bad tick should barely disturb the robot); after that, or if no
        QP ever succeeded, a joint PD towards the nominal posture holds the robot.
        """
        g = self.gains
        self.qp_failures += 1
        self._failure_streak += 1
        _LOG.warning("QP failed (%d in a row, %d total); using fallback torques", self._failure_streak, self.qp_failures)
        limits = self.robot.torque_limits
        if self._last_tau is not None and self._failure_streak <= g.fallback_ticks:
            tau = self._last_tau * g.fallback_decay**self._failure_streak
        else:
            model = self.robot.model
            q_err = pin.difference(model, state.q, self.robot.q_nominal)[N_BASE:]
            tau = g.fallback_kp * q_err - g.fallback_kd * state.v[N_BASE:]
        return np.clip(tau, -limits, limits)
