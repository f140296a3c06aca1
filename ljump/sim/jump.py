"""Run and run-jump-run simulations: the humanoid released at a gait TOF state, running under
the whole-body controller and the running state machine (:mod:`ljump.control.running`).

The only initial condition is the release state (:func:`release_state`): the robot posed in
flight (lead leg reaching forward, trailing leg folded), its CoM at the TOF height with the
gait's TOF velocity (a pure base translation: every body moves with the CoM velocity). After
t = 0 only the actuator torques (within their limits) act; the ground is MuJoCo's contact
(DESIGN §7); the only other force is the optional robustness push. The loop here differs from
:func:`ljump.sim.mujoco_sim.simulate` in that it starts moving and records step events; the
series are a :class:`~ljump.sim.mujoco_sim.SimResult` so the existing metrics and plots apply.

Entry points: :func:`run_simulation` (the loop), :func:`simulate_run` / :func:`simulate_jump`
(scenes, video, sim.json documents), :func:`run_command` (``ljump simulate
--speed/--gap/--plan``). The gait, the jump plan and its re-solves are in :mod:`ljump.sim.plans`;
the robustness checks in :mod:`ljump.sim.robustness`; the run's record
(:mod:`ljump.sim.run_record`), its sim.json document (:mod:`ljump.sim.run_summary`), its figures
(:mod:`ljump.sim.run_figures`) and the video and viewer hooks (:mod:`ljump.sim.frame_hooks`)
in modules of their own, whose names are re-exported here.
Choices made here for this humanoid (each explained where it is defined): the template point
3 cm below the CoM in running and 6 cm above it in the jump's stances (leg reach), a
forward-leaning pelvis (hip range), a take-off board from a calibration approach.
"""
from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from ljump.control.controller import ControllerGains, ControllerRobot, WholeBodyController
from ljump.control.robot import JOINT_NAMES, mujoco_to_pinocchio, pinocchio_to_mujoco
from ljump.control.running import (
    FootPlacement,
    GaitSpec,
    JUMP_STANCE_LABELS,
    JumpPlanner,
    RunnerSettings,
    RunningStateMachine,
    SlipRunPlanner,
    StepPlanner,
    StepRecord,
    other,
)
from ljump.control.runup import RunUp
from ljump.errors import ConfigError, SimulationError
from ljump.sim.bridge import FEET, controller_robot
from ljump.sim.frame_hooks import frame_hooks
from ljump.sim.model import FOOT_CONTACT_GEOMS
from ljump.sim.mujoco_sim import CONTACT_FORCE_THRESHOLD, foot_forces, joint_stop_torques, records_to_result
from ljump.sim.plans import (
    BOARD_WINDOW, JumpSetup, jump_plan, landing_replanner, running_gait, thrust_replanner,
)
# The run's record, its sim.json document and its figures live in modules of their own; their
# names are re-exported here, where the commands, examples and tests have always found them.
from ljump.sim.run_figures import RUN_FIGURES, save_run_figures
from ljump.sim.run_record import RunResult
from ljump.sim.run_summary import run_summary, stance_angular_impulse, step_speeds
from ljump.sim.scenarios import nominal_qpos
from ljump.sim.scenes import Gap, load_runway, pit_geom_ids
from ljump.sim.threads import single_threaded

_LOG = logging.getLogger(__name__)

RUN_ELBOW = -1.2  # [rad] elbow flexion while running
SPEED_GAIN = 0.2  # [rad s/m] Raibert-style speed term of the foot placement (FootPlacement)
#: [rad] ``ControllerGains.toe_off_margin`` of ``ljump simulate --toe-off``: the stance foot
#: rolls onto its toes at the ankle's stop (the QP's bound is 0.05 rad inside it).
TOE_OFF_MARGIN = -0.05
STANCE_SWING_SCALE = 0.3  # swing-foot weight factor in stance (ControllerGains.stance_swing_scale)
#: per-step integral gain on the forward speed error (FootPlacement.speed_integral_gain): the
#: proportional placement term alone left the run at 5.74 m/s median (-4.3%); with it: 6.01.
SPEED_INTEGRAL_GAIN = 0.3
#: [rad/(kg m²/s)] and [kg m²/s]: FootPlacement.pitch_momentum_gain / _deadband. A flight that
#: carries more than 8 kg m²/s of forward pitch momentum lands the next running foot closer
#: under the body (-0.005 rad per kg m²/s above that). Jittered run-jump-runs over the pit
#: completed 20 of 32 with it against 12 without (examples/05 --jumps 32, seeds 0-31), and 15
#: against 11 and 12 on seeds 2000-2031; the falls in the first step after the landing went from
#: 5 to 3 and from 10 to 5. It costs steady running after a slow release: 23 of 32 six-second runs released
#: 0.3 m/s slow completed against 28 without it. A deadband of 6: 16 and 15 of 32 jumps (seeds
#: 2000-2031, 3000-3031), but 19 of 32 slow releases.
PITCH_MOMENTUM_GAIN = -0.005
PITCH_MOMENTUM_DEADBAND = 8.0
#: [rad] forward pitch of the pelvis target while running (the torso's stays upright, the waist
#: takes the difference). The hip extends only to +0.5 rad, and at push-off the stance thigh
#: must be ~0.8 rad behind the vertical: with an upright pelvis the hip reached its range, the
#: QP cut the push (its range rows) and the whole body pitched forward 25-35 deg instead.
PELVIS_LEAN = 0.3


def pitch_rotation(angle: float) -> np.ndarray:
    """Rotation about the world y axis by ``angle`` [rad] (positive pitches a body forward)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


# -- initial posture ---------------------------------------------------------------------------

#: leg joint angles at release [rad]: (hip pitch, knee, ankle pitch); positive hip pitch is
#: extension, positive knee flexion, positive ankle pitch plantarflexion (models/README.md).
LEAD_LEG = (-0.9, 1.0, -0.1)  # thigh forward, shank near vertical, sole flat ~11 cm up at TOF
TRAIL_LEG = (0.3, 1.4, -0.5)  # thigh back, knee folded, toe down (the ankle can't flatten it)


def release_state(
    mj_model: mujoco.MjModel, pin_model: pin.Model, lead: str, com: np.ndarray, com_velocity: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo (qpos, qvel) of the robot in flight with its CoM at ``com`` moving at
    ``com_velocity`` (a pure base translation, zero joint velocities).

    The lead leg (next touchdown) reaches forward with the sole flat, the trailing leg is folded
    behind; arms and waist at the nominal posture (elbows flexed).
    """
    qpos = nominal_qpos(mj_model)
    for leg, angles in ((lead, LEAD_LEG), (other(lead), TRAIL_LEG)):
        for joint, value in zip(("hip_pitch", "knee", "ankle_pitch"), angles):
            qpos[mj_model.joint(f"{leg}_{joint}").qposadr[0]] = value
    for side in ("right", "left"):
        qpos[mj_model.joint(f"{side}_elbow").qposadr[0]] = RUN_ELBOW
    q, _ = mujoco_to_pinocchio(qpos, np.zeros(mj_model.nv))
    c = pin.centerOfMass(pin_model, pin_model.createData(), q)
    q[:3] += np.asarray(com, float) - c
    qpos, _ = pinocchio_to_mujoco(q, np.zeros(pin_model.nv))
    qvel = np.zeros(mj_model.nv)
    qvel[:3] = com_velocity  # pure translation: every body (and the CoM) moves with it
    return qpos, qvel


# -- the run -----------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ReplanPoint:
    """The run at the tick where the jump planner is about to re-solve a step: what
    :func:`run_simulation` gives its ``before_replan`` hook (:attr:`JumpPlanner.before_replan`).
    The hook runs inside the state machine's reference of that tick, after the robot's state
    was measured and before the controller's QP: a change to the controller's inputs (the
    machine, the weights) acts from this tick's QP on, a change to ``data``'s state from the
    tick's physics steps on.

    Attributes:
        step: ``"thrust"`` (at the apex before the thrust, as the CoM starts to fall) or
            ``"landing"`` (in the jump's flight, the first tick the landing's touchdown is
            placed).
        machine: the run's state machine (its ``settings``, ``placement`` and ``planner``).
        data: MuJoCo's data of the run (its state: ``qpos`` [m, rad], ``qvel`` [m/s, rad/s]).
        jump_angular_weight: the weights of the centroidal angular-momentum rows in the thrust
            and landing stances (the QP's, dimensionless), shape (3,). It is the array the loop
            assigns to the controller's weights at each tick of those stances, so a change
            made to it in place acts on them.
    """

    step: str
    machine: RunningStateMachine
    data: mujoco.MjData
    jump_angular_weight: np.ndarray


def _running_robot(robot: ControllerRobot, free: tuple[str, ...] = ("right_ankle_pitch", "left_ankle_pitch")) -> ControllerRobot:
    """The controller's robot with the leg joints' range bounds left to the simulator.

    The QP turns joint ranges into acceleration bounds over a 50 ms horizon. A running leg
    swings at 10-15 rad/s, and near the end of its range the bound asks for a deceleration the
    torque limits cannot give: the QP becomes infeasible (about one stance tick in ten at
    6 m/s, each answered by fallback torques). At liftoff the stance leg also needs more ankle
    dorsiflexion than the joint has (the heel must rise; the QP models the sole as fixed and
    flat). Without the bounds on the legs MuJoCo's joint limits stop the joints and the foot
    rolls onto its toes; arms and waist keep their bounds.
    """
    if robot.joint_limits is None or not free:
        return robot
    lo, hi = (np.array(a, dtype=float) for a in robot.joint_limits)
    # Each foot's ankle-pitch bound, for the controller to restore when the foot is on its toes.
    ankles = {foot: JOINT_NAMES.index(f"{foot}_ankle_pitch") for foot in robot.feet if f"{foot}_ankle_pitch" in free}
    toe_off = {foot: (i, float(lo[i])) for foot, i in ankles.items()}
    for i, name in enumerate(JOINT_NAMES):
        if name in free:
            lo[i], hi[i] = -1e3, 1e3
    return replace(robot, joint_limits=(lo, hi), toe_off=toe_off)


def load_models(gap: Gap | None = None, model_file: str | Path | None = None) -> tuple[mujoco.MjModel, mujoco.MjData, pin.Model]:
    """MuJoCo runway (with the pit ``gap``) and Pinocchio model of the humanoid: models/humanoid.xml,
    or ``model_file``, a variant written by ``models/build_humanoid.py --out`` (other torque
    limits or joint ranges). Pinocchio's loader comes first: it checks the file and the robot's
    structure (``ConfigError``)."""
    from ljump.control.robot import load_pinocchio

    pin_model, _ = load_pinocchio(model_file)
    mj_model, mj_data = load_runway(gap, model_file)
    return mj_model, mj_data, pin_model


def running_gains(toe_off: bool = False) -> ControllerGains:
    """Controller gains for running (stiffer CoM tracking: the stance lasts ~0.15 s); with
    ``toe_off`` the stance feet roll onto their toes at the ankle's stop (:data:`TOE_OFF_MARGIN`)."""
    return ControllerGains(
        com_kp=400.0,
        com_kd=40.0,
        swing_kp=900.0,
        swing_kd=60.0,
        weight_swing=5.0,
        angular_kd=5.0,
        weight_angular=0.5,
        # The body's pitch is what running loses first (leg swing in flight, off-axis GRFs in
        # stance); a heavier torso/pelvis weight than standing needs: 20-30 steps vs 4-13.
        weight_torso=5.0,
        weight_pelvis=2.0,
        flight_orientation_scale=0.3,
        stance_swing_scale=STANCE_SWING_SCALE,
        toe_off_margin=TOE_OFF_MARGIN if toe_off else None,
    )


def body_angular_momentum(mj_model: mujoco.MjModel, mj_data: mujoco.MjData, root: int) -> np.ndarray:
    """Angular momentum of the body under ``root`` about its CoM, world axes [kg m²/s], of the
    simulated robot at the data's current state.

    The true body's, not the controller model's (which carries the mass errors of the
    robustness checks). After ``mj_step`` the data's derived quantities are those of the step's
    start, so kinematics and CoM velocities are brought to the current state first (``mj_step``
    recomputes them anyway). In flight it is conserved up to the joints' armature (reflected
    rotor inertia outside the links): drifts of <= 0.24 kg m²/s per running flight, measured.
    """
    mujoco.mj_kinematics(mj_model, mj_data)
    mujoco.mj_comPos(mj_model, mj_data)
    mujoco.mj_comVel(mj_model, mj_data)
    mujoco.mj_subtreeVel(mj_model, mj_data)
    return mj_data.subtree_angmom[root].copy()


def _stopped(stop_after_steps: int | Callable[[list[StepRecord]], bool], steps: list[StepRecord]) -> bool:
    """Whether the completed ``steps`` end the run (see :func:`run_simulation`)."""
    if callable(stop_after_steps):
        return bool(stop_after_steps(steps))
    return len(steps) >= stop_after_steps


def _replan_hook(
    hook: Callable[[ReplanPoint], None], machine: RunningStateMachine, data: mujoco.MjData, jump_angular_weight: np.ndarray,
) -> Callable[[str, np.ndarray, np.ndarray], None]:
    """A :attr:`JumpPlanner.before_replan` that gives ``hook`` the run's :class:`ReplanPoint`
    (the planner's CoM and velocity are the state machine's of the tick: not repeated)."""

    def before_replan(step: str, com: np.ndarray, com_velocity: np.ndarray) -> None:
        hook(ReplanPoint(step, machine, data, jump_angular_weight))

    return before_replan


@single_threaded
def run_simulation(
    gait: GaitSpec,
    *,
    duration: float,
    planner: StepPlanner | None = None,
    gap: Gap | None = None,
    first_leg: str | None = None,
    release_velocity: np.ndarray | None = None,
    gains: ControllerGains | None = None,
    settings: RunnerSettings | None = None,
    placement: FootPlacement | None = None,
    control_rate: float = 1000.0,
    on_step: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
    models: tuple[mujoco.MjModel, mujoco.MjData, pin.Model] | None = None,
    controller_model: pin.Model | None = None,
    fall_height: float = 0.5,
    stop_after_steps: int | Callable[[list[StepRecord]], bool] | None = None,
    lateral_impulse: tuple[float, float, float] | None = None,
    swing_orientation_scale: float = 0.05,
    jump_angular_scale: float = 1.0,
    jump_flight_orientation_scale: float | None = None,
    pelvis_lean: float = PELVIS_LEAN,
    torso_lean: float = 0.0,
    before_replan: Callable[[ReplanPoint], None] | None = None,
) -> RunResult:
    """Release the humanoid at the gait's TOF and run for ``duration`` seconds.

    Args:
        gait: the gait to run (release state, placement, stance references).
        duration: simulated time [s].
        planner: stance references (default: SLIP running); a jump planner for the jump.
        gap: an optional pit in the runway.
        first_leg: leg of the first touchdown (default: the gait's leg).
        release_velocity: CoM velocity at release [m/s] (default: the gait's TOF velocity).
        gains: controller gains (default :func:`running_gains`).
        settings: running state machine tunables.
        placement: foot placement (default: dead-beat SLIP placement + :data:`SPEED_GAIN`).
        control_rate: controller frequency [Hz].
        on_step: hook after every physics step (video).
        models: pre-built (MuJoCo model, data, Pinocchio model) for the scene.
        controller_model: Pinocchio model the *controller* uses (e.g. with mass errors);
            default: the true one.
        fall_height: pelvis height below which the robot has fallen [m].
        stop_after_steps: end the run after this many completed stances, or when this
            predicate of the completed stances holds.
        lateral_impulse: (time [s], impulse [N s], duration [s]) of a lateral push on the
            pelvis (a robustness test disturbance through ``xfrc_applied``).
        swing_orientation_scale: weight of the swing soles' orientation rows relative to
            their position rows.
        pelvis_lean, torso_lean: forward pitch of the pelvis / torso targets [rad].
        jump_angular_scale: weight factor of the angular-momentum rows in thrust and landing.
        jump_flight_orientation_scale: ``flight_orientation_scale`` of the gains in the jump's
            flight (thrust liftoff to landing touchdown); default: the gains' own.
        before_replan: called with a :class:`ReplanPoint` when the jump planner is about to
            re-solve the thrust or the landing (once each); it takes the place of the
            planner's own :attr:`JumpPlanner.before_replan`. Needs a :class:`JumpPlanner`.
    """
    if duration <= 0 or not np.isfinite(duration):
        raise ConfigError(f"duration={duration!r} is not allowed: expected a number > 0 s")
    if before_replan is not None and not isinstance(planner, JumpPlanner):
        raise ConfigError(f"before_replan is not allowed with the planner {type(planner).__name__}: expected a "
                          "JumpPlanner (only it re-solves steps)")
    mj_model, mj_data, pin_model = load_models(gap) if models is None else models
    leg = gait.leg if first_leg is None else first_leg
    qpos_nom = nominal_qpos(mj_model)
    for side in ("right", "left"):
        qpos_nom[mj_model.joint(f"{side}_elbow").qposadr[0]] = RUN_ELBOW
    robot = _running_robot(controller_robot(mj_model, controller_model or pin_model, qpos_nom))
    controller = WholeBodyController(robot, gains or running_gains())
    base_gains = controller.gains
    jump_flight_gains = (
        base_gains
        if jump_flight_orientation_scale is None
        else replace(base_gains, flight_orientation_scale=jump_flight_orientation_scale)
    )
    angular_weight = controller.centroidal.weight[3:].copy()
    angular_weight_jump = angular_weight * jump_angular_scale
    for task, angle in ((controller.pelvis, pelvis_lean), (controller.torso, torso_lean)):
        # Runners lean forward: it leaves the hips room to extend behind the body at liftoff
        # (hip pitch range ends at +0.5 rad). The controller keeps these targets (the torso's
        # leans further before a thrust with RunnerSettings.approach_lean).
        task.set_target(pitch_rotation(angle))
    for task in controller.swing.values():
        # The swing sole's orientation is a wish, its position a must: a stiff flat-foot
        # target behind the hip drives the ankle into its dorsiflexion limit.
        task.weight[3:] *= swing_orientation_scale
    arm_idx = controller.arms.idx_q
    machine = RunningStateMachine(
        gait,
        planner or SlipRunPlanner(gait),
        first_leg=leg,
        settings=settings or RunnerSettings(),
        placement=placement or FootPlacement(gait, speed_gain=SPEED_GAIN, speed_integral_gain=SPEED_INTEGRAL_GAIN,
                                             pitch_momentum_gain=PITCH_MOMENTUM_GAIN,
                                             pitch_momentum_deadband=PITCH_MOMENTUM_DEADBAND),
        arm_nominal=np.asarray(robot.q_nominal)[arm_idx],
    )
    if isinstance(planner, JumpPlanner) and before_replan is not None:
        planner.before_replan = _replan_hook(before_replan, machine, mj_data, angular_weight_jump)
    v0 = gait.tof_velocity(leg) if release_velocity is None else np.asarray(release_velocity, float)
    com0 = np.array([0.0, 0.0, gait.tof_height + gait.com_offset])
    qpos, qvel = release_state(mj_model, pin_model, leg, com0, v0)

    dt = float(mj_model.opt.timestep)
    steps_per_tick = int(round(1.0 / (control_rate * dt)))
    if steps_per_tick < 1 or abs(steps_per_tick * dt * control_rate - 1.0) > 1e-6:
        raise ConfigError(f"control_rate {control_rate} Hz must divide the physics rate {1.0 / dt:g} Hz")
    n_steps = int(round(duration / dt))
    mujoco.mj_resetData(mj_model, mj_data)
    mj_data.qpos[:] = qpos
    mj_data.qvel[:] = qvel
    mujoco.mj_forward(mj_model, mj_data)

    foot_geoms = {s: frozenset(int(mj_model.geom(n).id) for n in names) for s, names in FOOT_CONTACT_GEOMS.items()}
    pit_ids = pit_geom_ids(mj_model)
    pelvis_id = int(mj_model.body("pelvis").id)
    torso_id = int(mj_model.body("torso").id)
    limits = np.array(mj_model.actuator_ctrlrange[:, 1], dtype=float)
    rec: dict[str, list[Any]] = {k: [] for k in ("t", "com", "com_ref", "com_vel", "tau", "pelvis", "tilt", "ok", "tick", "label", "phase", "pitch", "k", "k_plan", "stops")}
    ankle_ids = [int(mj_model.joint(f"{side}_ankle_pitch").id) for side in ("right", "left")]
    rec_grf: dict[str, list[np.ndarray]] = {s: [] for s in foot_geoms}
    rec_stance: dict[str, list[bool]] = {s: [] for s in foot_geoms}
    rec_touch: dict[str, list[bool]] = {s: [] for s in foot_geoms}
    rec_feet: dict[str, list[np.ndarray]] = {s: [] for s in foot_geoms}
    fell, fall_time, non_foot, pit_hits = False, None, 0, 0
    hook_time = 0.0
    statuses: list[tuple[float, str]] = []
    recovered: list[bool] = []  # per tick: answered by the recovery QP
    push_t, push_imp, push_dur = lateral_impulse if lateral_impulse is not None else (np.inf, 0.0, 0.0)
    torso_extra = 0.0  # [rad] the approach lean on the torso's target now
    wall0 = time.perf_counter()
    step = 0
    for step in range(n_steps):
        t = step * dt
        if step % steps_per_tick == 0:
            grf, others = foot_forces(mj_model, mj_data, foot_geoms)
            non_foot += others
            stops = np.zeros(mj_model.njnt)  # [N m] per joint id
            for joint, torque in joint_stop_torques(mj_data).items():
                stops[joint] = torque
            if pit_ids and any(int(c.geom1) in pit_ids or int(c.geom2) in pit_ids for c in mj_data.contact[: mj_data.ncon]):
                pit_hits += 1
            touching = {s: bool(f[2] > CONTACT_FORCE_THRESHOLD) for s, f in grf.items()}
            q, v = mujoco_to_pinocchio(mj_data.qpos, mj_data.qvel)
            tick0 = time.perf_counter()
            state = controller.measure(q, v)
            state_ms = (time.perf_counter() - tick0) * 1e3
            feet = {s: state.frame(FEET[s]).position for s in FEET}
            if step == 0:
                machine.start(t, state.com, state.com_velocity, feet)
            ref = machine.reference(t, state.com, state.com_velocity, feet, touching, state.centroidal_momentum[3:])
            lean = machine.torso_lean()
            if lean != torso_extra:
                controller.torso.set_target(pitch_rotation(torso_lean + lean))
                torso_extra = lean
            # Thrust and landing end in long flights: the body must leave the ground without
            # spin (angular momentum is conserved in flight), so their stances weight the
            # angular-momentum rows more than running does.
            jumping = machine.phase == "stance" and machine.label in JUMP_STANCE_LABELS
            controller.centroidal.weight[3:] = angular_weight_jump if jumping else angular_weight
            # In the long flight of the jump the body's pitch can only be held by moving limbs;
            # keep the torso/pelvis orientation weights of stance there.
            controller.gains = jump_flight_gains if (machine.phase == "flight" and machine.label == "landing") else base_gains
            out = controller.solve(state, ref, state_ms=state_ms)
            rec["tick"].append((time.perf_counter() - tick0) * 1e3)
            # The angular momentum rate the QP planned (NaN on a failed tick: its q̈ is NaN)
            rec["k_plan"].append(state.centroidal_momentum_rate(out.qdd)[3:])
            mj_data.ctrl[:] = np.clip(out.tau, -limits, limits)
            rec["t"].append(t)
            rec["com"].append(state.com)
            rec["com_ref"].append(np.asarray(ref.com, dtype=float))
            rec["com_vel"].append(state.com_velocity)
            rec["tau"].append(mj_data.ctrl.copy())
            rec["pelvis"].append(float(mj_data.xpos[pelvis_id, 2]))
            rec["ok"].append(out.qp_ok)
            recovered.append(out.recovered)
            rec["label"].append(machine.label)
            rec["phase"].append(machine.phase)
            for s in foot_geoms:
                rec_grf[s].append(grf[s])
                rec_stance[s].append(s in ref.stance)
                rec_touch[s].append(touching[s])
                rec_feet[s].append(np.array(feet[s]))
            torso_r = mj_data.xmat[torso_id].reshape(3, 3)
            zz = float(torso_r[2, 2])
            rec["tilt"].append(float(np.arccos(np.clip(zz, -1.0, 1.0))))
            rec["pitch"].append(float(np.arctan2(torso_r[0, 2], torso_r[2, 2])))
            down = mj_data.xpos[pelvis_id, 2] < fall_height or zz < 0.5 or not np.all(np.isfinite(mj_data.qpos))
            rec["k"].append(body_angular_momentum(mj_model, mj_data, pelvis_id))
            rec["stops"].append(stops)
            if not out.qp_ok and len(statuses) < 2000:
                statuses.append((t, out.status))
            if down:
                fell, fall_time = True, t
                _LOG.warning("robot fell at t = %.3f s", t)
                break
            if stop_after_steps is not None and _stopped(stop_after_steps, machine.steps):
                break
        mj_data.xfrc_applied[:] = 0.0
        if push_dur > 0 and push_t <= t < push_t + push_dur:
            mj_data.xfrc_applied[pelvis_id, 1] = push_imp / push_dur
        mujoco.mj_step(mj_model, mj_data)
        if on_step is not None:
            h0 = time.perf_counter()
            on_step(mj_model, mj_data)
            hook_time += time.perf_counter() - h0
    # The thrust and landing re-solves (seconds of IPOPT while the simulation waits) are not
    # part of the control loop's real-time budget; they are reported on their own.
    replan_time = float(sum(r.get("wall_time", 0.0) for r in getattr(planner, "replans", [])))
    wall = time.perf_counter() - wall0 - hook_time - replan_time
    sim_time = (step + 1) * dt

    stop_torque = np.array(rec["stops"], dtype=float).reshape(-1, mj_model.njnt)
    stop_peak = stop_torque.max(axis=0, initial=0.0)
    completed = not fell and (
        step == n_steps - 1 or (stop_after_steps is not None and _stopped(stop_after_steps, machine.steps)))
    sim = records_to_result(
        "run", rec, {"grf": rec_grf, "stance": rec_stance, "touching": rec_touch, "feet": rec_feet},
        nu=mj_model.nu, torque_limits=limits, fell=fell, fall_time=fall_time, completed=completed,
        sim_time=sim_time, wall_time=wall, qp_failures=controller.qp_failures,
        non_foot_contacts=non_foot, extras={
            "hook_time": hook_time, "replan_time": replan_time,
            "toe_off": base_gains.toe_off_margin is not None,
            "com_offset": float(gait.com_offset),
            # joints whose stop carried load (MuJoCo also keeps rows open near a stop at 0 N m)
            "joint_stops": {
                mj_model.joint(j).name: {"peak_torque": float(stop_peak[j]), "impulse": float(stop_torque[:, j].sum() / control_rate)}
                for j in np.flatnonzero(stop_peak > 0.0)
            },
        })
    return RunResult(
        sim, tuple(machine.steps), tuple(machine.events), pit_hits, tuple(rec["label"]), tuple(rec["phase"]),
        {"qp_failure_status": statuses}, np.array(rec["pitch"]), np.array(rec["k"]).reshape(-1, 3),
        stop_torque[:, ankle_ids], np.array(recovered, dtype=bool),
        planned_angular_rate=np.array(rec["k_plan"], dtype=float).reshape(-1, 3),
    )


# -- set-up and measurements -------------------------------------------------------------------



# -- command support ---------------------------------------------------------------------------

def simulate_run(
    speed: float,
    *,
    duration: float = 6.0,
    gap: float | None = None,
    video: str | Path | None = None,
    viewer: bool = False,
    config: Any = None,
    fps: float = 30.0,
    toe_off: bool = False,
    model_file: str | Path | None = None,
    com_offset: float | None = None,
) -> tuple[RunResult, dict[str, Any]]:
    """Steady running at ``speed`` [m/s] for ``duration`` [s], optionally over a runway with a
    pit (``gap`` [m] wide, starting 200 m ahead so a plain run never reaches it), optionally
    recorded (``video``) or shown (``viewer``); with ``toe_off`` the stance feet roll onto their
    toes at the ankle's stop (:data:`TOE_OFF_MARGIN`); ``model_file``: a humanoid variant
    (:func:`load_models`); ``com_offset``: the robot's CoM above the template point [m]
    (default :func:`~ljump.sim.plans.steady_com_offset`, which depends on ``toe_off``).
    Returns the result and its sim.json document."""
    gait = running_gait(speed, config, com_offset=com_offset, toe_off=toe_off)
    scene_gap = Gap(200.0 - 20.0 - 10.0, gap) if gap is not None else None
    mj_model, mj_data, pin_model = load_models(scene_gap, model_file)
    with frame_hooks(mj_model, mj_data, video, viewer, fps) as on_step:
        result = run_simulation(gait, duration=duration, models=(mj_model, mj_data, pin_model),
                                on_step=on_step, gains=running_gains(toe_off))
    return result, {**run_summary(result), "model_file": None if model_file is None else str(model_file)}


def _stops_line(stops: dict[str, dict[str, float]], top: int = 2) -> str:
    """The ``top`` joints whose range stops did the most (by impulse), for the summary."""
    if not stops:
        return "none engaged"
    ranked = sorted(stops.items(), key=lambda kv: -kv[1]["impulse"])[:top]
    return "; ".join(f"{name} peak {d['peak_torque']:.0f} N m, {d['impulse']:.1f} N m s" for name, d in ranked)


def run_command(args: Any, config: Any) -> int:
    """``ljump simulate --speed V [--gap W] [--plan FILE] ...``: simulate, print a summary,
    write sim.json (last) and figures; exit status 0 when the run completed without a fall."""
    # Each fallback tick (counted in sim.json) logs a warning; a bad run's hundreds of them
    # would bury the summary.
    logging.getLogger("ljump.control.controller").setLevel(logging.ERROR)
    speed = 6.0 if args.speed is None else float(args.speed)
    jumping = args.gap is not None or args.plan is not None
    if jumping:
        result, doc = simulate_jump(
            speed, gap=args.gap, plan_path=args.plan, duration=args.duration, video=args.video,
            viewer=args.viewer, config=config, toe_off=bool(getattr(args, "toe_off", False)),
            model_file=getattr(args, "model", None),
        )
    else:
        duration = 6.0 if args.duration is None else float(args.duration)
        result, doc = simulate_run(speed, duration=duration, video=args.video, viewer=args.viewer, config=config,
                                   toe_off=bool(getattr(args, "toe_off", False)), model_file=getattr(args, "model", None))
    s = result.sim
    speeds = ", ".join(f"{v:.2f}" for v in doc["step_speeds"])
    status = f"FELL at t = {s.fall_time:.3f} s" if s.fell else ("completed" if s.completed else "stopped")
    lines = [
        f"{doc['scenario']} at {speed:g} m/s: {status} ({s.sim_time:.2f} s simulated, {len(result.steps)} steps)",
        f"  step speeds [m/s]: {speeds}",
        f"  approach speed {doc['approach_speed']}, final speed {doc['final_speed']}, lateral drift {doc['lateral_drift']}",
        f"  peak |torque|/limit {doc['max_torque_ratio']:.2f}; QP failures {doc['qp_failures']}, "
        f"recovery-QP ticks {doc['qp_recoveries']}; non-foot contacts {doc['non_foot_contacts']}; pit contacts {doc['pit_contacts']}",
        f"  joint range stops (not actuators): {_stops_line(doc['joint_stops'])}",
        f"  controller tick: median {doc['controller_tick_ms']['median']:.2f} ms, p95 {doc['controller_tick_ms']['p95']:.2f} ms; "
        f"real-time factor {doc['realtime_factor']:.2f} (control loop + physics; thrust and landing re-solves {doc['replan_wall_time']:.1f} s)",
    ]
    if jumping:
        lines.append(f"  span: measured {doc['measured_span']}, template {doc['template_span']}; cleared gap: {doc.get('cleared_gap')}")
    if args.video:
        lines.append(f"  wrote {args.video}")
    from ljump.sim.runner import finish_simulate

    return finish_simulate(lines, args.out, lambda out: save_run_figures(result, out), doc,
                           s.fall_time if s.fell else None)


#: Config values of the jump plan the humanoid can execute (see :func:`jump_plan`).
#: Running stances before the thrust (issue 8: "after at least 6 running steps"). Over a pit
#: a run-up that arrives late may add up to RUNUP_STEPS (:class:`~ljump.control.runup.RunUp`).
#: With ``simulate_jump(runup_early=N)`` the take-off board is calibrated N stances later, so
#: one that arrives early can take off up to N stances sooner and still run STEPS_BEFORE. The
#: default is none: at N = 1 the 0.3 m/s fast approach completed its jump (it overshoots a
#: six-stance board), but the jittered batch fell from 20 to 10 of 32, as the nominal thrust
#: came after 7 running stances (docs/humanoid-jump.md, thirteenth session).
STEPS_BEFORE = 6
RUNUP_EARLY = 0
RUNUP_STEPS = 2
STEPS_AFTER = 6  # running stances after the landing
GAP_MARGIN = 0.15  # [m] take-off board (thrust foot centre) to the pit's near edge
#: [m] robot CoM above the template point in thrust and landing. At the template's liftoff
#: (|p_c - p_f| = 1.0 m) a robot CoM 6 cm above the template point puts the hip beyond the
#: leg's reach and the foot leaves early; 6 cm *below* lets the leg push to the end of the
#: plan's stance (measured spans ~2.2-2.6 m vs 1.7-1.9 m at +6 cm, with the 4 kN plan of 2.66 m).
#: It also sets where the thrust re-solve starts: running (CoM 3 cm above the template point)
#: at the gait's apex target puts the re-solve's apex 9 cm above the plan's TOF, and the
#: humanoid's plan loses ~2 m of span per metre of apex height (examples/06_approach_apex.py).
PLAN_OFFSET = -0.06
JUMP_ANGULAR_SCALE = 2.0  # angular-momentum weight factor in thrust and landing stances (3/3 flat jumps vs 2/3 at 1, spans shorter at 5)
#: torso/pelvis weight factor in the jump's flight (1.0: 4 of 16 jittered jumps completed, 0.3: 7;
#: twenty-eighth session, 32 jittered jumps: 0.1 15, 0.3 22, 0.5 22; docs/humanoid-jump.md)
JUMP_FLIGHT_ORIENTATION = 0.3


def board_layout(board_x: float, board_shift: float = 0.0) -> tuple[float, tuple[float, float]]:
    """Where the pit's near edge lies [m, world] and the thrust re-solve's board window (the
    thrust foot's range, offsets from ``board_x`` [m]) for a take-off board calibrated at
    ``board_x``: the pit :data:`GAP_MARGIN` after it and the window :data:`BOARD_WINDOW`,
    both with their far side ``board_shift`` [m] further on. A shift gives an approach that
    arrives early room for an uncramped plan, and the jump the pit further to clear: 0.2 m
    completed 17 of 32 flat-footed jittered jumps against 21; behind a toe-off approach with
    the approach lean, 0.25 m completed 14 against 12 (docs/humanoid-jump.md, seventeenth
    session)."""
    if not (math.isfinite(board_shift) and board_shift >= 0.0):
        raise ConfigError(f"board_shift={board_shift!r} is not allowed: expected a number >= 0 m")
    lo, hi = BOARD_WINDOW
    return board_x + (GAP_MARGIN + board_shift), (lo, hi + board_shift)


def _check_stance_count(name: str, value: int, least: int) -> int:
    """``value`` (a count of running stances named ``name``) if it is a whole number >= ``least``,
    else a one-line ConfigError naming it."""
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ConfigError(f"{name}={value!r} is not allowed: expected a whole number >= {least}")
    return value


def check_steps_before(steps_before: int) -> int:
    """``steps_before`` (:func:`simulate_jump`'s running stances before the thrust) if it is a
    whole number >= 1, else a one-line ConfigError. Issue 8 asks for at least
    :data:`STEPS_BEFORE`; fewer are for tests and studies."""
    return _check_stance_count("steps_before", steps_before, 1)


def check_runup_early(runup_early: int) -> int:
    """``runup_early`` (:func:`simulate_jump`'s, running stances) if it is a whole number >= 0,
    else a one-line ConfigError."""
    return _check_stance_count("runup_early", runup_early, 0)


def runs_after_landing(steps: list[StepRecord] | tuple[StepRecord, ...]) -> int:
    """Running stances completed after the landing stance (0 before the landing)."""
    labels = [s.label for s in steps]
    return labels[labels.index("landing") + 1 :].count("run") if "landing" in labels else 0


def jump_span(steps: tuple[StepRecord, ...]) -> float | None:
    """Thrust foot centre to landing foot centre along x [m] (None if either is missing)."""
    thrust = [s for s in steps if s.label == "thrust"]
    landing = [s for s in steps if s.label == "landing"]
    if not thrust or not landing:
        return None
    return float(landing[0].foot[0] - thrust[0].foot[0])


@dataclass(frozen=True)
class Board:
    """The take-off board of a calibration approach: thrust foot centre ``x`` [m, world] and
    ``lead``, how far it lay ahead of the CoM at the last flight's apex [m]; ``apexes``: the
    apex x of the flight before each of its stances [m, world] (index 0, the release's: NaN),
    what a stride trim steers onto (:class:`~ljump.control.runup.RunUp`)."""

    x: float
    lead: float
    apexes: tuple[float, ...] = ()


def release_off_speed(gait: GaitSpec, error: float) -> np.ndarray:
    """The release velocity [m/s] ``error`` [m/s] faster than the gait's TOF velocity (its
    first leg's), as the robustness cases' speed errors release the robot."""
    return gait.tof_velocity(gait.leg) + np.array([float(error), 0.0, 0.0])


def approach_board(
    setup: JumpSetup, steps_before: int = STEPS_BEFORE, plan_offset: float | None = None, replan: bool = True,
    *, gains: ControllerGains | None = None, model_file: str | Path | None = None,
    settings: RunnerSettings | None = None, with_speed_error: bool = False,
) -> Board:
    """Where the thrust foot lands after ``steps_before`` running steps: the take-off board.

    Measured by a calibration run of the same approach on a flat runway, stopped at the thrust
    touchdown, as a long jumper measures the run-up. The board's lead over the last apex lets
    a perturbed run-up choose its thrust stance (:class:`~ljump.control.runup.RunUp`). The
    robot's running is flatter than the template's (lower flights, shorter steps at the same
    speed), so the template's step length would put the board metres off. The last apexes of
    jittered approaches (examples/05) scatter about the board with an sd of 0.15 m. The
    calibration runs the jump's own controller ``gains``, robot (``model_file``) and
    state-machine ``settings``, without their ``approach_speed_error``: the board is where the
    unperturbed approach takes off, and a perturbed run meets it as it is.

    ``with_speed_error``: a diagnostic. The calibration keeps the settings' approach speed
    error and is released that much off the gait's speed, as the perturbed run is: the board is
    then where the perturbed approach takes off, so a run-up error is taken out of the jump
    (docs/humanoid-jump.md, twenty-first session).
    """
    error = 0.0 if settings is None else settings.approach_speed_error
    release = None
    if error != 0.0 and not with_speed_error:
        settings = replace(settings, approach_speed_error=0.0)
    elif error != 0.0:
        release = release_off_speed(setup.gait, error)
    mj_model, mj_data, pin_model = load_models(None, model_file)
    planner = JumpPlanner.from_plan(setup.plan, SlipRunPlanner(setup.gait), steps_before, plan_offset)
    # The thrust placement comes from the re-solved plan when the real run re-solves it: the
    # calibration must do the same (the nominal plan's thrust foot lands ~1 m elsewhere).
    planner.replan = thrust_replanner(setup) if replan else None
    result = run_simulation(
        setup.gait, duration=(steps_before + 3) * setup.gait.step_time + 1.0, planner=planner,
        models=(mj_model, mj_data, pin_model), stop_after_steps=steps_before + 1, gains=gains, settings=settings,
        release_velocity=release,
    )
    thrust = [s for s in result.steps if s.label == "thrust"]
    if not thrust:
        raise SimulationError(f"calibration approach did not reach the thrust (fell: {result.sim.fell})")
    # the apex is predicted from the liftoff before the thrust, as the run-up's decision is
    before = result.steps[: result.steps.index(thrust[0])]
    apexes = tuple(planner.apex_x(np.asarray(s.liftoff_com), np.asarray(s.liftoff_velocity)) for s in before)
    return Board(float(thrust[0].foot[0]), float(thrust[0].foot[0]) - apexes[-1], (math.nan, *apexes))


def simulate_jump(
    speed: float,
    *,
    gap: float | None = None,
    plan_path: str | Path | None = None,
    duration: float | None = None,
    video: str | Path | None = None,
    viewer: bool = False,
    config: Any = None,
    fps: float = 30.0,
    steps_before: int = STEPS_BEFORE,
    steps_after: int = STEPS_AFTER,
    setup: JumpSetup | None = None,
    plan_offset: float | None = None,
    replan: bool = True,
    jump_angular_scale: float | None = None,
    jump_flight_orientation: float | None = None,
    toe_off: bool = False,
    model_file: str | Path | None = None,
    runup_early: int = RUNUP_EARLY,
    board_shift: float = 0.0,
    board_with_speed_error: bool = False,
    **run_kwargs: Any,
) -> tuple[RunResult, dict[str, Any]]:
    """Run, thrust, flight, landing, run on (the humanoid in MuJoCo), optionally over a pit.

    The pit's near edge is :data:`GAP_MARGIN` after the predicted thrust foot centre; ``gap``
    defaults to none (flat runway). The run stops ``steps_after`` stances after the landing.
    ``run_kwargs`` go to :func:`run_simulation` (e.g. ``controller_model``, ``lateral_impulse``,
    ``release_velocity`` for robustness checks; ``before_replan``, a hook at the thrust's and the
    landing's re-solves, :class:`ReplanPoint`), to the jump's run only, not to the board's
    calibration approach (:func:`approach_board`, which takes only their ``settings``).
    ``replan``: re-solve thrust and landing at the measured apex before the thrust
    (:func:`thrust_replanner`). ``plan_offset``: robot CoM above the template point in thrust
    and landing [m] (default:
    :data:`PLAN_OFFSET`). The pit starts :data:`GAP_MARGIN` after the board measured by
    :func:`approach_board`. Returns the result and its sim.json document (with ``measured_span``,
    ``template_span``, ``gap``, ``cleared_gap``). ``toe_off``: the stance feet roll onto their toes
    at the ankle's stop (:data:`TOE_OFF_MARGIN`) in every stance, the calibration approach's too;
    ``model_file``: a humanoid variant (:func:`load_models`). ``runup_early``: over a pit, the
    board is calibrated with the thrust this many stances after ``steps_before``, and the thrust
    may still come after ``steps_before`` (see :data:`RUNUP_EARLY`). ``board_shift``: the pit
    and the end of the re-solve's board window that much further on [m] (:func:`board_layout`).
    ``board_with_speed_error``: the board's calibration approach runs with the settings'
    approach speed error (:func:`approach_board`'s ``with_speed_error``, a diagnostic).
    """
    check_steps_before(steps_before)
    check_runup_early(runup_early)
    board_layout(0.0, board_shift)  # a bad shift is an error before the calibration run
    if plan_offset is None:
        plan_offset = PLAN_OFFSET
    js = setup or jump_plan(speed, config, plan_path)
    gait = js.gait
    gains = running_gains(toe_off)
    scene_gap = None
    board_x = None
    board_window = None
    runup = None
    if gap is not None:
        calibrated = steps_before + runup_early
        board = approach_board(js, calibrated, plan_offset, replan, gains=gains, model_file=model_file,
                               settings=run_kwargs.get("settings"), with_speed_error=board_with_speed_error)
        board_x = board.x
        pit_start, board_window = board_layout(board_x, board_shift)
        scene_gap = Gap(pit_start, gap)
        settings = run_kwargs.get("settings") or RunnerSettings()  # the stride trim's gain and caps
        runup = RunUp(board.x, board.lead, max(steps_before, 1), calibrated + RUNUP_STEPS, board.apexes,
                      settings.stride_trim_gain, settings.stride_trim_cap, settings.stride_trim_raise_cap)
    mj_model, mj_data, pin_model = load_models(scene_gap, model_file)
    planner = JumpPlanner.from_plan(js.plan, SlipRunPlanner(gait), steps_before, plan_offset, runup=runup)
    replanner = thrust_replanner(js, board_x=board_x, board_window=board_window) if replan else None
    planner.replan = replanner
    landing_replan = landing_replanner(js) if replan else None
    planner.replan_landing = landing_replan
    most_before = steps_before if runup is None else runup.latest
    if duration is None:
        duration = (most_before + 2 + steps_after + 2) * gait.step_time + 1.0
    with frame_hooks(mj_model, mj_data, video, viewer, fps) as on_step:
        result = run_simulation(
            gait, duration=duration, planner=planner, models=(mj_model, mj_data, pin_model),
            on_step=on_step, stop_after_steps=lambda steps: runs_after_landing(steps) >= steps_after,
            jump_angular_scale=JUMP_ANGULAR_SCALE if jump_angular_scale is None else jump_angular_scale,
            jump_flight_orientation_scale=JUMP_FLIGHT_ORIENTATION if jump_flight_orientation is None else jump_flight_orientation,
            gains=gains, **run_kwargs,
        )
    span = jump_span(result.steps)
    doc = run_summary(result, template_span=js.template_span, measured_span=span)
    doc["model_file"] = None if model_file is None else str(model_file)
    doc["gap"] = None if scene_gap is None else {"start": scene_gap.start, "end": scene_gap.end, "width": scene_gap.width}
    labels = [s.label for s in result.steps]
    fewest_before = steps_before if runup is None else runup.earliest
    doc["jump_completed"] = (
        "thrust" in labels and labels.index("thrust") >= fewest_before and runs_after_landing(result.steps) >= steps_after
    )
    doc["span_error"] = None if span is None else (span - js.template_span) / js.template_span
    doc["cleared_gap"] = (
        None if scene_gap is None else bool(span is not None and result.pit_contacts == 0 and not result.sim.fell)
    )
    # How the feet sat relative to the pit: > 0 means the sole centre was on the runway side.
    thrust_steps = [st for st in result.steps if st.label == "thrust"]
    landing_steps = [st for st in result.steps if st.label == "landing"]
    doc["takeoff_margin"] = (
        scene_gap.start - thrust_steps[0].foot[0] if scene_gap is not None and thrust_steps else None
    )
    doc["landing_margin"] = (
        landing_steps[0].foot[0] - scene_gap.end if scene_gap is not None and landing_steps else None
    )
    before = [v for v, st in zip(step_speeds(result.steps), result.steps) if st.label == "run"]
    approach = before[2:steps_before]  # after the release transient, before the thrust
    doc["approach_speed"] = float(np.mean(approach)) if approach else doc["approach_speed"]
    after_idx = [i for i, st in enumerate(result.steps) if st.label == "landing"]
    if after_idx:
        sp = step_speeds(result.steps)[after_idx[0] + 1 :]
        doc["final_speed"] = float(np.mean(sp)) if sp else None
    doc["replan"] = None if replanner is None else {**replanner.state, "apex": planner.replans}  # type: ignore[attr-defined]
    doc["landing_replan"] = None if landing_replan is None else dict(landing_replan.state)  # type: ignore[attr-defined]
    if replanner is not None and replanner.state.get("ok"):  # type: ignore[attr-defined]
        # the span to compare with is the re-solved plan's
        doc["template_span"] = replanner.state["span"]  # type: ignore[attr-defined]
        doc["span_error"] = None if span is None else (span - doc["template_span"]) / doc["template_span"]
    doc["runup"] = None if runup is None else {
        "board_lead": runup.board_lead, "earliest": runup.earliest, "latest": runup.latest,
        "mirrored": planner.mirrored, **(planner.steering or {}),
        **({"trims": planner.trims} if planner.trims else {})}
    doc["plan"] = {
        "board_x": board_x,
        "board_with_speed_error": bool(board_with_speed_error),  # calibrated on the perturbed approach
        "template_span": js.template_span,
        "span": dict(js.result.span),
    }
    return result, doc


__all__ = [
    "Board",
    "GAP_MARGIN",
    "JUMP_ANGULAR_SCALE",
    "JUMP_FLIGHT_ORIENTATION",
    "LEAD_LEG",
    "PELVIS_LEAN",
    "PITCH_MOMENTUM_DEADBAND",
    "PITCH_MOMENTUM_GAIN",
    "PLAN_OFFSET",
    "RUNUP_EARLY",
    "RUNUP_STEPS",
    "RUN_ELBOW",
    "RUN_FIGURES",
    "ReplanPoint",
    "RunResult",
    "SPEED_GAIN",
    "SPEED_INTEGRAL_GAIN",
    "STANCE_SWING_SCALE",
    "STEPS_AFTER",
    "STEPS_BEFORE",
    "TOE_OFF_MARGIN",
    "TRAIL_LEG",
    "approach_board",
    "board_layout",
    "body_angular_momentum",
    "check_runup_early",
    "check_steps_before",
    "jump_span",
    "load_models",
    "pitch_rotation",
    "release_off_speed",
    "release_state",
    "run_command",
    "run_simulation",
    "run_summary",
    "running_gains",
    "runs_after_landing",
    "save_run_figures",
    "simulate_jump",
    "simulate_run",
    "stance_angular_impulse",
    "step_speeds",
]
