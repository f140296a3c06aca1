"""Running state machine: template references -> :class:`ControlReference` at every tick.

A running humanoid alternates single-leg stance and flight. :class:`RunningStateMachine`
turns the 3D-SLIP template (and, for the jump, a :class:`~ljump.jump.plan.JumpPlan`) into what
the whole-body controller tracks, tick by tick, from parts that live in modules of their own:

- **stance** (:mod:`ljump.control.stance_reference`): the CoM follows a 3D-SLIP stance
  trajectory simulated from the *measured* touchdown state about the *measured* foot and
  re-planned from the measured state every 10 ms (:class:`SlipStanceReference`; the foot
  plant's impact would otherwise leave a reference that asks for forces off the leg axis). The
  spring's rest length is lengthened smoothly by the amount that brings the liftoff energy back
  to the gait's (:func:`energy_matched_stance`): the template conserves energy, the robot loses
  some at every foot plant. A half-sine of vertical acceleration then aims the flight's apex at
  the gait's TOF height. The stance ends at the reference's liftoff, or earlier when the foot
  has left the ground (toe-off).
- **flight**: the CoM is ballistic (no force is available); the controller regulates the
  centroidal angular momentum and moves the feet.
- **foot placement** (:mod:`ljump.control.foot_placement`): at every flight tick the apex (TOF)
  state is predicted ballistically from the measured CoM, its error to the gait's TOF
  (:class:`GaitSpec`, :mod:`ljump.control.gait_spec`) goes through the dead-beat gain of the
  return-map Jacobian (:func:`ljump.gait.feedback.foot_placement_gain`), and eq. (12) gives the
  touchdown point from the corrected angles.
- **swing feet** (:class:`SwingTrajectory`, :mod:`ljump.control.swing`): relative to the CoM
  in x/y (a Hermite curve that swings the foot back before touchdown), rise and timed descent
  in z.
- **what each stance tracks** (:mod:`ljump.control.step_planners`): :class:`SlipRunPlanner`
  for running steps; :class:`JumpPlanner` for run steps, then the plan's thrust and landing
  stances re-anchored on the measured approach (optionally re-solved at the apex), then run
  again.
- **arms**: shoulder pitch against the opposite leg.

This module keeps the state machine and its :class:`RunnerSettings`, and re-exports the parts'
names. Pure NumPy: no MuJoCo, no CasADi (DESIGN §2 import rule). Units SI, world frame,
x forward.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ljump.control.controller import ControlReference
# The state machine's parts live in modules of their own; their names are re-exported here,
# where the API, the simulations and the examples have always imported them from.
from ljump.control.foot_placement import FootPlacement, Placement, ballistic, predicted_apex, time_to_height
from ljump.control.gait_spec import GRAVITY, LEGS, MIRROR_Y, GaitSpec, other
from ljump.control.stance_reference import (
    ProgressIndexedStance,
    SampledStance,
    SlipStanceReference,
    StanceReference,
    aimed_at_apex,
    apex_correction,
    energy_matched_stance,
    half_sine_push,
    slip_stance,
)
from ljump.control.runup import STRIDE_TRIM_CAP, check_stride_trim
from ljump.control.step_planners import JumpPlanner, PlanStep, SlipRunPlanner, StepPlanner, StepRecord
from ljump.control.swing import SwingTrajectory
from ljump.errors import ConfigError

STANCE_LABELS: tuple[str, ...] = ("run", "thrust", "landing")  # StepRecord.label's values
JUMP_STANCE_LABELS: tuple[str, ...] = ("thrust", "landing")  # the plan's stances among them
#: what RunnerSettings.toe_off_stances may name: the stance labels, and "run-on", the running
#: stances after a jump's landing only
TOE_OFF_LABELS: tuple[str, ...] = (*STANCE_LABELS, "run-on")
#: [m/s] bound on RunnerSettings.approach_speed_error: an error perturbs the gait; a run at
#: another speed is another gait (``ljump.sim.plans.running_gait(speed)``).
MAX_APPROACH_SPEED_ERROR = 1.0


@dataclass(frozen=True)
class RunnerSettings:
    """Tunables of :class:`RunningStateMachine`.

    Attributes:
        swing_height: swing-foot apex above the ground [m].
        descent_speed: downward sole speed at the planned touchdown [m/s].
        retraction: touchdown foot velocity relative to the CoM, as a fraction of -v_com
            (1: the foot lands at rest on the ground; 0: it lands moving with the body) [-].
        landing_retraction: the same for the swing into a jump's landing (None: ``retraction``).
            The landing's foot is planned only ~4.5 cm ahead of the CoM, and at 0.5 and 5.7 m/s
            the retracting foot loses ~3 mm of that reach for every millisecond it comes late.
            At 0, 0.25 and 0.75, 22, 20 and 18 of 32 jittered run-jump-runs completed against 22
            at 0.5 (docs/humanoid-jump.md, twenty-eighth session): a knob for a study.
        min_flight: a touchdown is accepted this long after liftoff at the earliest [s].
        replan_until: stop re-planning the touchdown point this long before touchdown [s].
        arm_gain: shoulder pitch per metre of opposite-foot lead [rad/m].
        elbow: elbow flexion while running [rad] (negative = flexed).
        max_arm: bound on the shoulder pitch swing [rad].
        liftoff_pitch: toe-down pitch of the swing foot just after liftoff [rad].
        touchdown_clearance: the swing sole's planned touchdown height above the ground [m]: a
            sole that lags its target by a few cm (it does, in flight) then lands on time.
        jump_touchdown_clearance: the same for the thrust touchdown (and the landing's, unless
            ``landing_touchdown_clearance`` is set) [m]. At 0 the thrust foot lands early and
            ~0.2 m short of its plan (the body runs over it, the thrust brakes too little and the
            span is 70-85% of the plan's); 3 cm: 96-98%.
        landing_touchdown_clearance: the same for the landing touchdown [m]; ``None``: the
            thrust's. Set at the thrust's liftoff, when the landing foot's swing is aimed.
        early_touchdown: a contact more than this long before the planned touchdown is a
            stumble (toe drag), not a touchdown: the swing goes on [s].
        toe_off_stances: the stance labels (``run``, ``thrust``, ``landing``) in which a stance
            foot may roll onto its toes, when the controller does toe-off at all
            (:attr:`ControlReference.toe_off`); ``run-on``: the running stances after a jump's
            landing only. Toe-off in the running stances removes their liftoff shortfall, but
            the jump, tuned on flat feet, completes less often behind it (docs/humanoid-jump.md,
            fourteenth session).
        toe_off_ramp_stances, toe_off_ramp_shift: after a jump's landing, the k-th running
            stance's toe-off margin is shifted by ``toe_off_ramp_shift * (1 - k / n)`` [rad]
            (:attr:`ControlReference.toe_off_shift`), n = ``toe_off_ramp_stances`` (0: no
            shift). A foot that rolls at once behind a flat-footed landing swings the leaning
            body back and the run-on falls (9 of 32 jittered jumps); rolling later in the
            first stances and at the stop from the n-th on (n = 4) completed 45 of 64, against
            44 on flat feet, with less ankle-stop impulse (docs/humanoid-jump.md, sixteenth
            session).
        approach_lean, approach_lean_from: extra forward pitch of the torso's target [rad]
            from the running stance with index ``approach_lean_from`` (0-based) on, through
            the flight into the thrust of a run-jump-run (:class:`JumpPlanner`; a steady run
            never leans); the target is upright again from the thrust's touchdown. A
            flat-footed approach reaches the
            thrust with the torso pitched ~25 deg forward, and the thrust's QP spends that lean
            against the forward spin of its second half (the thrust leaves with the pitch
            momentum it came with); a toe-off approach arrives upright and its thrust adds
            ~14 kg m²/s of forward spin. 0.4 rad from the sixth stance (index 5) on gave the
            toe-off approach's thrust -1.2 instead of +17.3 kg m²/s and 12 instead of 10 of 32
            jittered jumps (docs/humanoid-jump.md, seventeenth session).
        approach_lean_until: the running stances that lean end before this index (None: every
            one before the thrust); the flight into the thrust leans whatever its index. A
            run-up that postpones its thrust past the earliest stance otherwise runs leaned
            for one or two stances more: behind the toe-off approach held 0.3 m/s slow (no
            trim), the 5 thrusts after 7 or 8 stances left with the torso pitched 37-38 deg
            (median) against 19 deg after six, and none completed. Ended after the sixth
            (``approach_lean_until=6``), they left at 6.5-30 deg, and 2 more of 128 jittered
            jumps completed in four batches with the lowering-only stride trim, so it stays off
            (docs/humanoid-jump.md, thirty-fourth session).
        jump_tuck_height: the thrust leg's sole height above the ground at the end of its
            swing in the jump's flight [m], in [0, ``swing_height``] (its horizontal path is the
            running schedule's). A lower tuck brings the first run-on touchdown down sooner (a
            median 7 instead of 17 ms late at 0.1 m), but the outcomes do not follow across
            conditions: at 0.1 m the README's jittered batches complete 49 of 64 unperturbed
            against 44 and 6 of 32 held 0.3 m/s fast against 3, but 37 of 64 held slow against
            42, and the CI's two-step short jump falls (docs/humanoid-jump.md, twenty-ninth and
            thirtieth sessions).
        contact_loss_time, min_stance_fraction: the stance ends early when the stance foot has
            reported no contact for ``contact_loss_time`` [s] after ``min_stance_fraction`` of
            the reference's duration with the CoM rising (the foot plant's bounce also opens
            the contact for a few ms). The robot's leg runs out of reach (toe-off) before the
            template's does; a stance that goes on after that makes the QP push a foot that is
            in the air, and the foot slams back: at 6 m/s that ghost stance gave the body half
            of its liftoff pitch momentum (~8 of ~18 kg m²/s).
        recovery_rate: after a jump's landing or a release more than this off the gait's
            speed, the run aims at the speed it has and moves that aim this much per step
            towards the gait's [m/s per step]. Asking for the gait's speed at once places the
            foot far under the body (or far ahead, braking) and the next steps stumble: after
            a landing at 6.3-6.6 m/s, braking to 6 m/s at once completed 8 and 8 of 32 jittered
            run-jump-runs over the pit, ramped down 11 and 12 of 32.
        approach_speed_error: the run aims at the gait's speed plus this [m/s] from the
            release until the jump's landing (a run without a jump: throughout), with no ramp
            back: issue 8's "±0.3 m/s error in approach speed" held over the whole approach.
            A release off the gait's speed alone is gone within two stances (the ramp above):
            released 0.3 m/s fast, the jump's approach averaged 5.79 m/s against the
            unperturbed 5.91 (docs/humanoid-jump.md, twentieth session).
        stride_trim_gain, stride_trim_cap: a run-jump-run's approach steers its flights'
            apexes onto the board's calibration run (:class:`~ljump.control.runup.RunUp`'s
            stride trim: the next flight aims ``gain`` [m/m] times the apex's lead over the
            calibration's, per flight left, lower, at most ``cap`` [m]); gain 0: no trim.
            Off by default (docs/humanoid-jump.md, thirty-third session).
        stride_trim_raise_cap: the stride trim's largest raise of an aim [m] (a run-up
            behind its calibration); None: ``stride_trim_cap``; 0: the trim only lowers.
        progress_stances: the jump stances (``thrust``, ``landing``) whose CoM reference runs
            by the CoM's progress over the foot instead of by the clock
            (:class:`~ljump.control.stance_reference.ProgressIndexedStance`): the robot, which
            does not execute the template's foot plant, runs ahead of a clock-indexed jump
            stance and meets its late push with its leg already inclined. ``()``: none.
    """

    swing_height: float = 0.35
    descent_speed: float = 0.6
    retraction: float = 0.5
    min_flight: float = 0.05
    replan_until: float = 0.04
    arm_gain: float = 1.2
    elbow: float = -1.2
    max_arm: float = 0.7
    liftoff_pitch: float = 0.5
    recovery_rate: float = 0.15
    early_touchdown: float = 0.04
    touchdown_clearance: float = 0.0
    jump_touchdown_clearance: float = 0.03
    landing_touchdown_clearance: float | None = None
    landing_retraction: float | None = None
    contact_loss_time: float = 0.008
    jump_tuck_height: float = 0.3
    min_stance_fraction: float = 0.6
    toe_off_stances: tuple[str, ...] = STANCE_LABELS
    toe_off_ramp_stances: int = 0
    toe_off_ramp_shift: float = -0.2
    approach_lean: float = 0.0
    approach_lean_from: int = 5
    approach_lean_until: int | None = None
    approach_speed_error: float = 0.0
    progress_stances: tuple[str, ...] = ()
    stride_trim_gain: float = 0.0
    stride_trim_cap: float = STRIDE_TRIM_CAP
    stride_trim_raise_cap: float | None = None

    def __post_init__(self) -> None:
        check_stride_trim(self.stride_trim_gain, self.stride_trim_cap, self.stride_trim_raise_cap)
        if set(self.progress_stances) - set(JUMP_STANCE_LABELS):
            raise ConfigError(
                f"progress_stances={','.join(self.progress_stances)!r} is not allowed: "
                f"expected labels among {','.join(JUMP_STANCE_LABELS)}"
            )
        if set(self.toe_off_stances) - set(TOE_OFF_LABELS):
            raise ConfigError(
                f"toe_off_stances={','.join(self.toe_off_stances)!r} is not allowed: "
                f"expected labels among {','.join(TOE_OFF_LABELS)}"
            )
        if self.toe_off_ramp_stances < 0:
            raise ConfigError(f"toe_off_ramp_stances={self.toe_off_ramp_stances!r} is not allowed: expected a number >= 0")
        if self.approach_lean_from < 0:
            raise ConfigError(f"approach_lean_from={self.approach_lean_from!r} is not allowed: expected a whole number >= 0")
        if self.approach_lean_until is not None and not (
            isinstance(self.approach_lean_until, int) and not isinstance(self.approach_lean_until, bool)
            and self.approach_lean_until > self.approach_lean_from
        ):
            raise ConfigError(
                f"approach_lean_until={self.approach_lean_until!r} is not allowed: expected None or a whole number "
                f"> approach_lean_from={self.approach_lean_from}"
            )
        if self.landing_touchdown_clearance is not None and not (0.0 <= self.landing_touchdown_clearance <= 0.2):
            raise ConfigError(f"landing_touchdown_clearance={self.landing_touchdown_clearance!r} is not allowed: "
                              "expected a height in [0, 0.2] m (or None: the thrust's)")
        if not (0.0 <= self.jump_tuck_height <= self.swing_height):
            raise ConfigError(f"jump_tuck_height={self.jump_tuck_height!r} is not allowed: "
                              f"expected a height in [0, swing_height={self.swing_height}] m")
        if self.landing_retraction is not None and not (0.0 <= self.landing_retraction <= 1.0):
            raise ConfigError(f"landing_retraction={self.landing_retraction!r} is not allowed: "
                              "expected a fraction in [0, 1] (or None: retraction's)")
        if not (math.isfinite(self.approach_lean) and abs(self.approach_lean) < 0.5 * math.pi):
            raise ConfigError(f"approach_lean={self.approach_lean!r} is not allowed: expected a pitch in (-pi/2, pi/2) rad")
        if not (math.isfinite(self.approach_speed_error) and abs(self.approach_speed_error) <= MAX_APPROACH_SPEED_ERROR):
            raise ConfigError(
                f"approach_speed_error={self.approach_speed_error!r} is not allowed: "
                f"expected a speed within ±{MAX_APPROACH_SPEED_ERROR} m/s"
            )

    def retraction_for(self, label: str) -> float:
        """The swing's touchdown retraction (see :attr:`retraction`) into the stance ``label``."""
        return self.landing_retraction if label == "landing" and self.landing_retraction is not None else self.retraction

    def clearance(self, label: str) -> float:
        """The swing sole's planned touchdown height above the ground [m] for a touchdown
        into the stance labelled ``label``."""
        if label == "landing" and self.landing_touchdown_clearance is not None:
            return self.landing_touchdown_clearance
        return self.jump_touchdown_clearance if label in JUMP_STANCE_LABELS else self.touchdown_clearance

    def torso_lean(self, label: str, phase: str, steps: Sequence[StepRecord]) -> float:
        """Extra forward pitch of the torso's target [rad] while the state machine is in
        ``phase`` (``flight`` or ``stance``) before the stance labelled ``label``, after the
        completed ``steps`` (see :attr:`approach_lean`)."""
        if self.approach_lean == 0.0 or len(steps) < self.approach_lean_from:
            return 0.0
        if any(st.label == "thrust" for st in steps) or (phase == "stance" and label == "thrust"):
            return 0.0
        into_thrust = phase == "flight" and label == "thrust"
        if self.approach_lean_until is not None and len(steps) >= self.approach_lean_until and not into_thrust:
            return 0.0
        return self.approach_lean

    def toe_off(self, label: str, steps: Sequence[StepRecord]) -> tuple[bool, float]:
        """Whether a stance foot may roll onto its toes in the stance labelled ``label`` that
        follows the completed ``steps``, and the shift of its toe-off margin [rad]."""
        labels = [st.label for st in steps]
        run_on = label == "run" and "landing" in labels
        allowed = label in self.toe_off_stances or (run_on and "run-on" in self.toe_off_stances)
        if not (allowed and run_on and self.toe_off_ramp_stances):
            return allowed, 0.0
        k = len(labels) - labels.index("landing") - 1  # running stances since the landing
        return allowed, self.toe_off_ramp_shift * max(0.0, 1.0 - k / self.toe_off_ramp_stances)


@dataclass
class RunningStateMachine:
    """Flight/stance state machine of a run: the per-tick reference provider.

    It starts in flight (the robot is released at a TOF state) with ``first_leg`` landing
    next. Touchdown = the expected foot reports contact after ``min_flight``; liftoff = the end
    of the stance reference. Swing feet follow :class:`SwingTrajectory`, re-targeted from the
    foot placement while in flight.

    Args:
        gait: the gait (placement and nominal timing).
        planner: stance references per step (SLIP running or a jump plan).
        first_leg: the leg of the first touchdown.
        settings: tunables.
        placement: the foot placement (default: dead-beat SLIP placement of ``gait``).
        arm_nominal: nominal arm joint targets (arm_joints order: right sp, sr, elbow, left ...).
    """

    gait: GaitSpec
    planner: StepPlanner
    first_leg: str = "right"
    settings: RunnerSettings = field(default_factory=RunnerSettings)
    placement: FootPlacement | None = None
    arm_nominal: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.first_leg not in LEGS:
            raise ConfigError(f"first_leg={self.first_leg!r} is not allowed: expected one of {LEGS}")
        if self.placement is None:
            self.placement = FootPlacement(self.gait)
        self.phase = "flight"
        self.next_leg = self.first_leg
        self.stance_leg: str | None = None
        self.stance_ref: StanceReference | None = None
        self.t_phase = 0.0
        self.steps: list[StepRecord] = []
        self.swing: dict[str, SwingTrajectory] = {}
        self.current_placement: Placement | None = None
        self.events: list[tuple[str, float]] = []
        self._td_record: dict[str, object] = {}
        self._label = self.planner.next_label(0)
        self._no_contact_since: float | None = None
        self._pitch_momentum = 0.0  # [kg m²/s] the body's k_y, as last given to reference()

    @property
    def label(self) -> str:
        """Label of the current / next stance (``run``, ``thrust``, ``landing``)."""
        return self._label

    def torso_lean(self) -> float:
        """Extra forward pitch of the torso's target at this tick [rad]
        (:meth:`RunnerSettings.torso_lean`); 0 in a run without a jump, which has no thrust to
        lean into."""
        if not isinstance(self.planner, JumpPlanner):
            return 0.0
        return self.settings.torso_lean(self._label, self.phase, self.steps)

    # -- helpers -----------------------------------------------------------------------------

    def nominal_touchdown_rel(self, leg: str) -> np.ndarray:
        """Foot - CoM at a nominal ``leg`` touchdown (eq. 12 with the gait angles) [m]."""
        gs = self.gait
        th, ph = gs.angles(leg)
        leg_vec = gs.l_td * np.array([math.sin(th) * math.cos(ph), -math.sin(th) * math.sin(ph), -math.cos(th)])
        return gs.p_hip(leg) + leg_vec - gs.offset

    def _end_velocity(self, com_velocity: np.ndarray) -> np.ndarray:
        return -self.settings.retraction_for(self._label) * np.asarray(com_velocity, float)[:2]

    def start(self, t: float, com: np.ndarray, com_velocity: np.ndarray, feet: Mapping[str, np.ndarray]) -> None:
        """Initialise at release (in flight): swing trajectories from the current foot positions.

        The feet are taken as moving with the body (zero joint velocities at release).
        """
        gs = self.gait
        s = self.settings
        self.t_phase = t
        self.phase = "flight"
        # Released off the gait's speed: start at the release speed and ramp (see
        # RunnerSettings.recovery_rate). Aiming at the gait's speed from the first step, 9 and
        # 6 of 16 six-second runs released 0.3 m/s slow completed (two batches; the falls at
        # steps 5-6); ramped, 11 and 14 of 16. 0.3 m/s fast: 15 of 16 either way.
        if s.approach_speed_error != 0.0:  # held until the landing, whatever the release
            self._set_speed_target(gs.speed + s.approach_speed_error)
        else:
            self._aim_at_measured_speed(float(com_velocity[0]))
        pl = self._plan(t, com, com_velocity)
        lead, trail = self.next_leg, other(self.next_leg)
        zero = np.zeros(2)
        f_lead = np.asarray(feet[lead], float)
        f_trail = np.asarray(feet[trail], float)
        ground = self.placement.ground_height + self.settings.touchdown_clearance  # type: ignore[union-attr]
        self.swing[lead] = SwingTrajectory(
            (f_lead - com)[:2], zero, float(f_lead[2]), t, (pl.foot - pl.com)[:2], self._end_velocity(com_velocity),
            pl.touchdown_time, ground, apex_z=0.0, descent_speed=s.descent_speed,
        )
        self.swing[trail] = SwingTrajectory(
            (f_trail - com)[:2], zero, float(f_trail[2]), t, self.nominal_touchdown_rel(trail)[:2],
            self._end_velocity(com_velocity), pl.touchdown_time + gs.step_time, ground,
            apex_z=ground + s.swing_height, descent_speed=s.descent_speed,
        )
        self.current_placement = pl

    def _plan(self, t: float, com: np.ndarray, vel: np.ndarray) -> Placement:
        custom = self.planner.placement(self._label, self.next_leg, t, com, vel)
        if custom is not None:
            return custom
        return self.placement.plan(self.next_leg, t, com, vel, self._pitch_momentum)  # type: ignore[union-attr]

    def _set_speed_target(self, speed: float | None) -> None:
        self.placement.speed_target = speed  # type: ignore[union-attr]
        self.placement.speed_bias = 0.0  # type: ignore[union-attr]
        setter = getattr(self.planner, "set_speed_target", None)
        if setter is not None:
            setter(speed)

    def _holding_approach_speed(self) -> bool:
        """The aim is held at the approach's speed error: one is set and no landing is done."""
        return self.settings.approach_speed_error != 0.0 and all(st.label != "landing" for st in self.steps)

    def _near_gait_speed(self, speed: float) -> bool:
        """``speed`` [m/s] is within one ``recovery_rate`` of the gait's."""
        return abs(speed - self.gait.speed) <= self.settings.recovery_rate

    def _aim_at_measured_speed(self, speed: float) -> None:
        """After a release or a landing at ``speed`` [m/s]: aim the next steps at it if it is
        more than ``recovery_rate`` off the gait's (then :meth:`_ramp_speed_target` brings the
        aim back step by step), else at the gait's own."""
        self._set_speed_target(None if self._near_gait_speed(speed) else speed)

    def _ramp_speed_target(self, speed: float) -> None:
        """Aim the next steps at ``speed`` [m/s] moved ``recovery_rate`` towards the gait's
        speed; within one rate of it, at the gait's own (speed target ``None``)."""
        if self._near_gait_speed(speed):
            self._set_speed_target(None)
        else:
            self._set_speed_target(speed + math.copysign(self.settings.recovery_rate, self.gait.speed - speed))

    def arm_targets(self, com: np.ndarray, feet: Mapping[str, np.ndarray]) -> np.ndarray:
        """Shoulder pitch against the opposite foot's lead (positive pitch = arm back)."""
        s = self.settings
        base = np.zeros(6) if self.arm_nominal is None else np.asarray(self.arm_nominal, float).copy()
        out = base.copy()
        for k, side in enumerate(("right", "left")):
            lead = float(feet[other(side)][0] - com[0])
            out[3 * k + 0] = base[3 * k + 0] + float(np.clip(-s.arm_gain * lead, -s.max_arm, s.max_arm))
            out[3 * k + 2] = s.elbow
        return out

    # -- per tick ----------------------------------------------------------------------------

    def reference(
        self,
        t: float,
        com: np.ndarray,
        com_velocity: np.ndarray,
        feet: Mapping[str, np.ndarray],
        touching: Mapping[str, bool],
        angular_momentum: np.ndarray | None = None,
    ) -> ControlReference:
        """Advance the state machine with the measurements of this tick and give the reference.

        Args:
            t: time [s]; com, com_velocity: measured CoM [m, m/s];
            feet: measured sole positions [m]; touching: measured foot contact flags;
            angular_momentum: measured centroidal angular momentum [kg m²/s, world axes]; its
                pitch (y) component enters the running placements
                (:attr:`FootPlacement.pitch_momentum_gain`). ``None``: taken as zero.
        """
        s = self.settings
        self._pitch_momentum = 0.0 if angular_momentum is None else float(np.asarray(angular_momentum, float)[1])
        gs = self.gait
        com = np.asarray(com, float)
        com_velocity = np.asarray(com_velocity, float)
        if self.phase == "flight":
            leg = self.next_leg
            pl = self.current_placement
            expected = pl is None or t >= pl.touchdown_time - s.early_touchdown
            if touching.get(leg, False) and t - self.t_phase >= s.min_flight and expected:
                self._touchdown(t, com, com_velocity, np.asarray(feet[leg], float))
            else:
                pl = self.current_placement
                if pl is None or pl.touchdown_time - t > s.replan_until:
                    pl = self._plan(t, com, com_velocity)
                    self.current_placement = pl
                    self.swing[leg].retarget(t, pl.foot - pl.com, pl.touchdown_time, self._end_velocity(com_velocity))
                    trail = other(leg)
                    if trail in self.swing:
                        self.swing[trail].retarget(
                            t, self.nominal_touchdown_rel(trail), pl.touchdown_time + gs.step_time
                        )
        if self.phase == "stance":
            assert self.stance_ref is not None and self.stance_leg is not None
            tau = t - self.t_phase
            update = getattr(self.stance_ref, "update", None)
            if update is not None:
                update(tau, com, com_velocity)
            if touching.get(self.stance_leg, False):
                self._no_contact_since = None
            elif self._no_contact_since is None:
                self._no_contact_since = t
            lost = (
                self._no_contact_since is not None
                and t - self._no_contact_since >= s.contact_loss_time - 1e-9
                and tau >= s.min_stance_fraction * self.stance_ref.duration
                and float(com_velocity[2]) > 0.0
            )
            if tau >= self.stance_ref.duration or lost:
                self._liftoff(t, com, com_velocity, feet)
            else:
                p, v, a = self.stance_ref.at(tau)
                swing_leg = other(self.stance_leg)
                targets = {swing_leg: self.swing[swing_leg].at(t, com, com_velocity, a)} if swing_leg in self.swing else {}
                toe_off, shift = s.toe_off(self._label, self.steps)
                return ControlReference(
                    p, v, a, frozenset({self.stance_leg}), targets, np.zeros(3), self.arm_targets(com, feet),
                    toe_off=toe_off, toe_off_shift=shift,
                )
        # flight: the CoM is ballistic whatever the controller does
        grav = np.array([0.0, 0.0, -gs.g])
        targets = {leg: traj.at(t, com, com_velocity, grav) for leg, traj in self.swing.items()}
        return ControlReference(
            com.copy(), com_velocity.copy(), grav, frozenset(), targets, np.zeros(3), self.arm_targets(com, feet)
        )

    def _touchdown(self, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> None:
        leg = self.next_leg
        if self._label == "run":
            self.placement.update_speed(float(vel[0]))  # type: ignore[union-attr]
        foot_ground = foot.copy()
        foot_ground[2] = self.placement.ground_height  # type: ignore[union-attr]
        self.stance_ref = self.planner.stance(self._label, t, com, vel, foot_ground)
        # the flight after this stance is aimed at the planner's apex (a stride trim's, else
        # the gait's TOF height), and the placement takes its apex error against that aim;
        # a planner without the attribute aims at the gait's
        self.placement.apex_offset = float(getattr(self.planner, "apex_offset", 0.0))  # type: ignore[union-attr]
        if self._label in self.settings.progress_stances:
            self.stance_ref = ProgressIndexedStance(self.stance_ref)  # type: ignore[arg-type]
        self.phase = "stance"
        self.stance_leg = leg
        self.t_phase = t
        self._no_contact_since = None
        pl = self.current_placement
        self._td_record = {
            "leg": leg,
            "label": self._label,
            "touchdown_time": t,
            "planned_touchdown_time": float(pl.touchdown_time) if pl is not None else np.nan,
            "foot": tuple(float(x) for x in foot_ground),
            "planned": tuple(float(x) for x in (pl.foot if pl is not None else foot_ground)),
            "touchdown_com": tuple(float(x) for x in com),
            "touchdown_velocity": tuple(float(x) for x in vel),
            "tof_error": tuple(float(x) for x in (pl.tof_error if pl is not None else np.full(3, np.nan))),
        }
        self.events.append((f"touchdown_{leg}", t))

    def _liftoff(self, t: float, com: np.ndarray, vel: np.ndarray, feet: Mapping[str, np.ndarray]) -> None:
        leg = self.stance_leg
        assert leg is not None
        gs = self.gait
        assert self.stance_ref is not None
        _, v_ref, _ = self.stance_ref.at(self.stance_ref.duration)
        self.steps.append(
            StepRecord(
                liftoff_time=t,
                liftoff_com=tuple(float(x) for x in com),  # type: ignore[arg-type]
                liftoff_velocity=tuple(float(x) for x in vel),  # type: ignore[arg-type]
                reference_liftoff_velocity=tuple(float(x) for x in v_ref),  # type: ignore[arg-type]
                **self._td_record,  # type: ignore[arg-type]
            )
        )
        self.events.append((f"liftoff_{leg}", t))
        self.phase = "flight"
        self.t_phase = t
        self.next_leg = other(leg)
        finished = self._label
        self.planner.steer(len(self.steps), self.next_leg, com, vel)
        self._label = self.planner.next_label(len(self.steps))
        if finished == "landing":
            self._aim_at_measured_speed(float(vel[0]))
        elif finished == "run" and not self._holding_approach_speed():
            target = self.placement.speed_target  # type: ignore[union-attr]
            if target is not None:
                self._ramp_speed_target(target)
        pl = self._plan(t, com, vel)
        self.current_placement = pl
        lo = np.asarray(feet[leg], float)
        ground = self.placement.ground_height + self.settings.touchdown_clearance  # type: ignore[union-attr]
        s = self.settings
        if finished == "thrust":
            # The jump's long flight: the thrust leg swings on the running schedule (it is
            # still 0.7-0.8 m behind the CoM as the landing foot strikes) and ends its swing
            # high, clear of the far edge. Brought forward under the body by the landing
            # instead (a long jumper's knee drive), it pitched the body forward in the flight
            # (angular momentum is conserved): landing liftoff at 44 deg, 0 of 32 jittered
            # run-jump-runs completed against 15 of 32.
            self.swing[leg] = SwingTrajectory(
                (lo - com)[:2], -vel[:2], float(lo[2]), t, self.nominal_touchdown_rel(leg)[:2], np.zeros(2),
                pl.touchdown_time + gs.step_time, ground + s.jump_tuck_height, apex_z=ground + s.swing_height,
                descent_speed=0.0, pitch_start=s.liftoff_pitch,
            )
        else:
            self.swing[leg] = SwingTrajectory(
                (lo - com)[:2], -vel[:2], float(lo[2]), t, self.nominal_touchdown_rel(leg)[:2], self._end_velocity(vel),
                pl.touchdown_time + gs.step_time, ground, apex_z=ground + s.swing_height,
                descent_speed=s.descent_speed, pitch_start=s.liftoff_pitch,
            )
        self.swing[self.next_leg].retarget(t, pl.foot - pl.com, pl.touchdown_time, self._end_velocity(vel))
        self.swing[self.next_leg].ground = self.placement.ground_height + s.clearance(self._label)  # type: ignore[union-attr]
        # The thrust leg's swing through the jump's flight ends hovering at its tuck height
        # (descent speed 0). Now that it swings to a touchdown, it must come down as a running
        # foot does, and go on below the ground if late. With the tuck's 0 its sole met the
        # ground with no speed, and the target then stayed on the ground: the first running
        # touchdown after the landing came 15-31 ms late in jumps that completed, and 76-87 ms
        # late in the four traced ones that fell two steps after the landing.
        self.swing[self.next_leg].descent_speed = s.descent_speed


__all__ = [
    "aimed_at_apex",
    "apex_correction",
    "half_sine_push",
    "JumpPlanner",
    "PlanStep",
    "ProgressIndexedStance",
    "GaitSpec",
    "FootPlacement",
    "Placement",
    "RunnerSettings",
    "RunningStateMachine",
    "SampledStance",
    "SlipRunPlanner",
    "SlipStanceReference",
    "StanceReference",
    "StepPlanner",
    "StepRecord",
    "SwingTrajectory",
    "energy_matched_stance",
    "slip_stance",
    "ballistic",
    "predicted_apex",
    "time_to_height",
    "other",
    "GRAVITY",
    "LEGS",
    "MIRROR_Y",
]
