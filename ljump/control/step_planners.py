"""What each stance of a run tracks: :class:`SlipRunPlanner` (running steps) and
:class:`JumpPlanner` (running steps, the plan's thrust and landing re-solved at the apex, running
steps again), with :class:`PlanStep`, a plan stance cut foot-relative, and :class:`StepRecord`,
one stance as the state machine saw it.

Pure NumPy (DESIGN §2 import rule). Units SI, world frame, x forward.
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ljump.control.foot_placement import Placement, ballistic, predicted_apex, time_to_height
from ljump.control.gait_spec import GRAVITY, MIRROR_Y, GaitSpec, other
from ljump.control.runup import RunUp
from ljump.control.stance_reference import SampledStance, SlipStanceReference, StanceReference, aimed_at_apex, slip_stance
from ljump.errors import ConfigError

#: the landing stance references :attr:`JumpPlanner.landing_stance` may name
LANDING_STANCES: tuple[str, ...] = ("plan", "slip")
#: the :class:`JumpPlanner` fields :func:`check_planner_field` checks
CHECKED_PLANNER_FIELDS: tuple[str, ...] = ("steps_before", "landing_reach", "landing_stance")


def check_planner_field(name: str, value: object) -> None:
    """A ConfigError naming ``name``, ``value`` and what is allowed if ``value`` is not one the
    :class:`JumpPlanner` field ``name`` takes; fields outside :data:`CHECKED_PLANNER_FIELDS`
    pass. (A caller that changes a planner's field in a running simulation checks it here,
    as the constructor does.)"""
    if name == "steps_before" and not (isinstance(value, numbers.Integral) and not isinstance(value, bool) and value >= 0):
        raise ConfigError(f"steps_before={value!r} is not allowed: expected a whole number >= 0")
    if name == "landing_reach" and not (
        isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and -0.1 <= value <= 0.3
    ):
        raise ConfigError(f"landing_reach={value!r} is not allowed: expected a distance in [-0.1, 0.3] m")
    if name == "landing_stance" and value not in LANDING_STANCES:
        raise ConfigError(f"landing_stance={value!r} is not allowed: expected one of {', '.join(LANDING_STANCES)}")


@dataclass(frozen=True)
class StepRecord:
    """One stance of the run as the state machine saw it.

    Attributes:
        leg: stance leg; label: ``run`` | ``thrust`` | ``landing``.
        touchdown_time, liftoff_time: [s] (liftoff: end of the stance reference).
        planned_touchdown_time: the touchdown time the foot placement predicted at its last
            re-plan in the flight before (``replan_until`` before it at the latest) [s]; NaN if
            there was none. A touchdown later than this is a late swing foot, or a flight that
            fell short of its prediction.
        foot: measured foot position at touchdown [m]; planned: planned touchdown point [m].
        touchdown_com, touchdown_velocity: measured CoM state at touchdown [m, m/s].
        tof_error: apex error used for the placement (NaN if none).
        liftoff_com, liftoff_velocity: measured CoM state at liftoff [m, m/s].
        reference_liftoff_velocity: the stance reference's liftoff CoM velocity [m/s].
    """

    leg: str
    label: str
    touchdown_time: float
    liftoff_time: float
    foot: tuple[float, float, float]
    planned: tuple[float, float, float]
    touchdown_com: tuple[float, float, float]
    touchdown_velocity: tuple[float, float, float]
    tof_error: tuple[float, float, float]
    liftoff_com: tuple[float, float, float] = (np.nan, np.nan, np.nan)
    liftoff_velocity: tuple[float, float, float] = (np.nan, np.nan, np.nan)
    reference_liftoff_velocity: tuple[float, float, float] = (np.nan, np.nan, np.nan)
    planned_touchdown_time: float = np.nan


class StepPlanner(Protocol):
    """Decides, step by step, how the next stance is referenced (SLIP running or a plan step).

    ``next_label(index)`` names the step ``index`` (0-based count of stances so far), after
    ``steer(index, leg, com, vel)`` has seen the liftoff state before it;
    ``stance(label, t, com, vel, foot)`` builds its stance reference; ``placement(label, leg, t,
    com, vel)`` its touchdown point (``None``: use the SLIP foot placement).
    """

    def next_label(self, index: int) -> str: ...

    def steer(self, index: int, leg: str, com: np.ndarray, vel: np.ndarray) -> None: ...

    def stance(self, label: str, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> StanceReference: ...

    def placement(self, label: str, leg: str, t: float, com: np.ndarray, vel: np.ndarray) -> Placement | None: ...


@dataclass
class SlipRunPlanner:
    """Every step is a steady-running SLIP step, energy-matched to the gait (see module doc).

    The robot does not track its stance reference perfectly (it lifts off a little slower than
    the template), so the energy target carries an integral correction: at every touchdown the
    measured energy deficit to the gait's, ``E* - (|v|²/2 + g z)`` per mass, is added to the
    offset with gain ``energy_gain`` (bounded by ``max_energy_offset``).

    Attributes:
        gait: the gait.
        energy_matching: lengthen the leg in stance to reach the target energy.
        energy_gain: integral gain per step [-].
        max_energy_offset: bound on the offset [J/kg].
        energy_offset: the current offset [J/kg] (state).
        replan_period: stance re-planning period [s] (:class:`SlipStanceReference`); inf: never.
        aim_apex: add the vertical correction that makes each flight peak at the gait's TOF
            height (:meth:`SlipStanceReference._aim_apex`). Without it 0 of 8 six-second runs at
            6 m/s stayed up (flights of 0.05-0.35 s); with it 8 of 8.
        apex_offset: the last stance's apex aim above the gait's TOF height [m] (state; its
            energy target moves with it, ``g`` per metre); next_apex_offset: the next
            running stance's, which :meth:`stance` takes over (a stride trim sets it,
            :class:`~ljump.control.runup.RunUp`; 0: the gait's apex).
    """

    gait: GaitSpec
    energy_matching: bool = True
    energy_gain: float = 0.5
    max_energy_offset: float = 3.0
    energy_offset: float = 0.0
    replan_period: float = 0.01
    speed_target: float | None = None
    aim_apex: bool = True
    apex_offset: float = 0.0
    next_apex_offset: float = 0.0

    def set_speed_target(self, speed: float | None) -> None:
        """Run at ``speed`` [m/s] instead of the gait's (``None``: the gait's): the energy target
        changes by the kinetic energy difference."""
        self.speed_target = None if speed is None else float(speed)

    def target_energy(self) -> float:
        """Energy per mass the stances aim at, before the integral offset [J/kg]."""
        gs = self.gait
        if self.speed_target is None:
            return gs.energy
        return gs.energy - 0.5 * (gs.speed**2 - self.speed_target**2)

    def next_label(self, index: int) -> str:
        return "run"

    def steer(self, index: int, leg: str, com: np.ndarray, vel: np.ndarray) -> None:
        """Nothing to decide: every step runs."""

    def stance(self, label: str, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> StanceReference:
        gs = self.gait
        if not self.energy_matching:
            st = slip_stance(np.asarray(com, float) - gs.offset, vel, foot, gs.k_s, gs.mass, g=gs.g)
            return SampledStance(st.t, st.position + gs.offset, st.velocity, st.acceleration, st.foot)
        ground = float(foot[2])
        measured = 0.5 * float(vel @ vel) + gs.g * (float(com[2]) - gs.com_offset - ground)
        aimed = self.target_energy() + gs.g * self.apex_offset  # what the flight just ended aimed at
        self.energy_offset = float(
            np.clip(self.energy_offset + self.energy_gain * (aimed - measured),
                    -self.max_energy_offset, self.max_energy_offset)
        )
        self.apex_offset = self.next_apex_offset
        return self.slip_reference(com, vel, foot)

    def slip_reference(self, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> SlipStanceReference:
        """The energy-matched SLIP stance from a touchdown now (robot CoM [m], its velocity
        [m/s], the foot on the ground [m]), with the current energy offset and no update of
        it (:meth:`stance` updates it first)."""
        gs = self.gait
        ground = float(foot[2])
        target = self.target_energy() + self.energy_offset + gs.g * (ground + self.apex_offset)
        return SlipStanceReference.at_touchdown(
            com, vel, foot, gs.k_s, gs.mass, target, g=gs.g, offset=gs.offset, replan_period=self.replan_period,
            apex_height=gs.tof_height + ground + self.apex_offset if self.aim_apex else None,
        )

    def placement(self, label: str, leg: str, t: float, com: np.ndarray, vel: np.ndarray) -> Placement | None:
        return None


@dataclass(frozen=True)
class PlanStep:
    """A stance of a :class:`~ljump.jump.plan.JumpPlan` (thrust or landing), foot-relative.

    Attributes:
        label: ``thrust`` | ``landing``; leg: its stance leg.
        t: stance clock [s] (0 at touchdown); com_rel: CoM - foot [m] (n, 3);
        velocity, acceleration: CoM [m/s, m/s²] (n, 3).
        touchdown_height: template CoM height at touchdown [m].
        foot_rel: foot - CoM at touchdown [m].
        plan_foot: foot position in the plan's world [m]; touchdown_time: plan clock [s].
    """

    label: str
    leg: str
    t: np.ndarray
    com_rel: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    touchdown_height: float
    foot_rel: np.ndarray
    plan_foot: np.ndarray
    touchdown_time: float

    @classmethod
    def from_plan(cls, plan: object, label: str) -> PlanStep:
        """Cut the ``label`` stance out of a JumpPlan (duck-typed: segments, contacts, arrays)."""
        segs = [s for s in plan.segments if s.kind == "stance" and s.step == label]  # type: ignore[attr-defined]
        if len(segs) != 1:
            raise ConfigError(f"the jump plan must have exactly one {label!r} stance, found {len(segs)}")
        seg = segs[0]
        contact = plan.contacts[seg.contact]  # type: ignore[attr-defined]
        t_plan = np.asarray(plan.t)  # type: ignore[attr-defined]
        sel = (t_plan >= seg.t_start - 1e-12) & (t_plan <= seg.t_end + 1e-12)
        foot = np.asarray(contact.position, float)
        pos = np.asarray(plan.com_position)[sel]  # type: ignore[attr-defined]
        return cls(
            label=label,
            leg=str(contact.foot),
            t=t_plan[sel] - seg.t_start,
            com_rel=pos - foot[None, :],
            velocity=np.asarray(plan.com_velocity)[sel],  # type: ignore[attr-defined]
            acceleration=np.asarray(plan.com_acceleration)[sel],  # type: ignore[attr-defined]
            touchdown_height=float(pos[0, 2]),
            foot_rel=foot - pos[0],
            plan_foot=foot,
            touchdown_time=float(seg.t_start),
        )

    @classmethod
    def from_step(cls, step: object, label: str, leg: str, mass: float, g: float = GRAVITY) -> PlanStep:
        """A re-simulated template step (:class:`ljump.jump.simulate.SimulatedStep`,
        duck-typed: t, com_position, com_velocity, grf, foot_position, flight_time) as a plan
        stance; its acceleration is ``grf / mass - g``."""
        pos = np.asarray(step.com_position, float)  # type: ignore[attr-defined]
        foot = np.asarray(step.foot_position, float)  # type: ignore[attr-defined]
        acc = np.asarray(step.grf, float) / mass + np.array([0.0, 0.0, -g])  # type: ignore[attr-defined]
        return cls(
            label=label, leg=leg, t=np.asarray(step.t, float), com_rel=pos - foot[None, :],  # type: ignore[attr-defined]
            velocity=np.asarray(step.com_velocity, float), acceleration=acc,  # type: ignore[attr-defined]
            touchdown_height=float(pos[0, 2]), foot_rel=foot - pos[0], plan_foot=foot,
            touchdown_time=float(step.flight_time),  # type: ignore[attr-defined]
        )

    def mirrored(self) -> PlanStep:
        """The same stance on the other leg: every lateral (y) component negated. The 3D-SLIP
        is mirror-symmetric, so this is the plan of the mirrored approach."""
        flip = MIRROR_Y
        return PlanStep(
            label=self.label, leg=other(self.leg), t=self.t.copy(), com_rel=self.com_rel * flip,
            velocity=self.velocity * flip, acceleration=self.acceleration * flip,
            touchdown_height=self.touchdown_height, foot_rel=self.foot_rel * flip,
            plan_foot=self.plan_foot * flip, touchdown_time=self.touchdown_time,
        )

    def reference(self, foot: np.ndarray, com: np.ndarray, offset: np.ndarray) -> SampledStance:
        """The stance reference about the measured ``foot``, for the robot CoM (``offset`` above
        the template point). The measured touchdown CoM ``com`` differs from the plan's; that
        difference is blended out linearly over the stance, so the reference starts where the
        robot is and ends on the plan's liftoff state relative to the foot."""
        pos = np.asarray(foot, float)[None, :] + self.com_rel + np.asarray(offset, float)[None, :]
        delta = np.asarray(com, float) - pos[0]
        dur = float(self.t[-1])
        w = 1.0 - self.t / dur
        pos = pos + w[:, None] * delta[None, :]
        vel = self.velocity - delta[None, :] / dur
        return SampledStance(self.t.copy(), pos, vel, self.acceleration.copy(), np.asarray(foot, float).copy(), self.label)


@dataclass
class JumpPlanner:
    """Run (SLIP steps), then the plan's thrust and landing stances, then run again.

    Step ``index`` (0-based count of stances): ``< steps_before`` run, ``steps_before`` thrust,
    ``steps_before + 1`` landing, then run. With ``runup`` the thrust's stance is chosen during
    the approach instead (:class:`~ljump.control.runup.RunUp`, decided at each liftoff by
    :meth:`steer`). A thrust on the other leg than the plan's runs the mirrored plan
    (:meth:`PlanStep.mirrored`, and the re-solves below on the mirrored state).

    With ``replan`` (template apex position, velocity -> new thrust and landing steps, or
    ``None`` to keep the plan), the thrust and landing are re-solved once, at the measured apex
    before the thrust (``replans`` records it). Thrust and landing touchdowns are placed
    relative to the predicted touchdown CoM as in the plan (same foot - CoM vector, the plan's
    touchdown height), so the plan is re-anchored on the robot's actual approach.

    Attributes:
        run: the SLIP planner of the running steps.
        thrust, landing: the plan's stances.
        steps_before: running stances before the thrust (without ``runup``).
        runup: the take-off board and the stances that may be the thrust (``None``: the
            thrust is stance ``steps_before``).
        offset: robot CoM minus template point [m] (:attr:`GaitSpec.offset`).
        ground_height: [m].
        aim_landing_apex: add to the landing stance the vertical push (:func:`aimed_at_apex`)
            that makes the flight after it peak at the running gait's TOF height. The humanoid's
            landing (least squares, liftoff leg <= 1 m) lifts off at +0.3 m/s where running
            needs ~1.1: the first running step after it came 0.14 s late and the body fell.
        before_replan: called as ``before_replan(step, com, com_velocity)`` with ``step``
            ``"thrust"`` or ``"landing"`` and the robot CoM [m] and its velocity [m/s] of the
            tick, once per step, when that step's re-solve is about to run (its ``replan`` /
            ``replan_landing`` is set and it has not run yet; the thrust's at the apex, as the
            CoM starts to fall). The re-solve reads the planner's fields after the call, so the
            hook may change them (``None`` for the step's re-solve skips it). A caller's view
            of the run at that point, e.g. to fork it (examples/08); ``None``: no call.
        landing_reach: the landing foot is placed this much further ahead of the CoM than the
            plan's foot, along the flight's horizontal velocity [m], in [-0.1, 0.3] (the stance
            reference, anchored on the measured foot, follows it). 0: the plan's foot, 4.5 cm
            ahead of the CoM. At 0.06 m the landing leaves with 5.4 kg m²/s less forward spin on
            26 of 27 jittered jumps, but 38 of 64 complete against 44 (docs/humanoid-jump.md,
            thirty-first session): a knob for a study of the run-on, not a fix.
        landing_stance: the landing stance's CoM reference, one of :data:`LANDING_STANCES`:
            ``"plan"``, the plan's landing stance anchored on the measured foot (with
            ``aim_landing_apex``'s push); ``"slip"``, the running steps' energy-matched SLIP
            stance from the measured touchdown state, aimed at the gait's TOF height
            (:meth:`SlipRunPlanner.slip_reference`). The foot is placed by the plan either way.
            ``"slip"`` alone completed 10 of 32 jittered jumps against 22 (the SLIP vaults over
            the plan's foot, 2.5 cm ahead of the CoM, and lifts off low); with the foot 0.10-0.20 m
            further ahead (``landing_reach``) 20 of 32, and held 0.3 m/s fast 7 of 32 against 3,
            held slow 17 of 32 against 22 (docs/humanoid-jump.md, thirty-second session).
    """

    run: SlipRunPlanner
    thrust: PlanStep
    landing: PlanStep
    steps_before: int = 6
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ground_height: float = 0.0
    replan: Callable[[np.ndarray, np.ndarray], tuple[PlanStep, PlanStep] | None] | None = None
    replans: list[dict[str, object]] = field(default_factory=list)
    replan_landing: Callable[[np.ndarray, np.ndarray], PlanStep | None] | None = None
    aim_landing_apex: bool = True
    runup: RunUp | None = None
    before_replan: Callable[[str, np.ndarray, np.ndarray], None] | None = None
    landing_reach: float = 0.0
    landing_stance: str = "plan"

    def __post_init__(self) -> None:
        for name in CHECKED_PLANNER_FIELDS:
            check_planner_field(name, getattr(self, name))
        self._replanned = False
        self._landing_replanned = False
        self._mirrored = False  # the thrust is on the other leg than the plan's
        #: stance index of the thrust; with a run-up, None until :meth:`steer` decides it
        self.thrust_index: int | None = self.steps_before if self.runup is None else None
        self.steering: dict[str, object] | None = None  # the run-up's decision (sim.json)
        self._first_apex_x: float | None = None  # [m] the first flight apex steer() saw
        self._strides_seen = 0  # apex-to-apex strides since then
        #: the stride trim's changes of the apex aim, one per trimmed stance (sim.json's runup)
        self.trims: list[dict[str, float]] = []

    @property
    def apex_offset(self) -> float:
        """The current stance's apex aim above the gait's TOF height [m] (the stride trim's;
        0 in the thrust and the landing)."""
        return self.run.apex_offset

    def steer(self, index: int, leg: str, com: np.ndarray, vel: np.ndarray) -> None:
        """At a liftoff: whether stance ``index`` (on ``leg``, after the flight from ``com``,
        ``vel`` [m, m/s]) is the thrust (with :attr:`runup`, see
        :class:`~ljump.control.runup.RunUp`); a thrust on the other leg than the plan's takes
        the mirrored plan."""
        if self.runup is not None and self.runup.trim_gain > 0.0:
            flight_apex_x = self.apex_x(com, vel)
            trim = self.runup.apex_trim(index, flight_apex_x)
            self.run.next_apex_offset = trim
            if trim != 0.0:
                self.trims.append({"index": index, "apex_x": flight_apex_x, "apex_offset": trim})
        if self.thrust_index is None:
            assert self.runup is not None
            apex_x = self.apex_x(com, vel)
            stride = self._mean_stride(apex_x, float(vel[0]))
            if not self.runup.thrust_now(index, apex_x, stride):
                return
            self.thrust_index = index
            self.steering = {"thrust_index": index, "leg": leg, "apex_x": apex_x, "stride": stride,
                             "lead_error": self.runup.lead_error(apex_x)}
        if index == self.thrust_index and leg != self.thrust.leg:
            self._mirrored = not self._mirrored
            self.thrust, self.landing = self.thrust.mirrored(), self.landing.mirrored()

    def _mean_stride(self, apex_x: float, speed: float) -> float:
        """The stride to the next apex [m]: the mean apex-to-apex distance since the first apex
        :meth:`steer` saw, ``apex_x`` [m] being the latest (before any: the gait's step at
        ``speed`` [m/s]). A single apex-to-apex distance scatters: a high flight peaks late, a
        low one early (0.82-1.36 m in one approach, against a mean of 1.09 m). With the last
        one as the stride, the 0.3 m/s slow approach passed over the stance 0.415 m short of
        the calibrated lead (half its 0.82 m stride: 0.411 m) and took the next, 0.92 m past
        it, where the re-solve found no thrust on the board (docs/humanoid-jump.md,
        twentieth session)."""
        if self._first_apex_x is None:
            self._first_apex_x = apex_x
            return speed * self.run.gait.step_time
        self._strides_seen += 1
        return (apex_x - self._first_apex_x) / self._strides_seen

    def apex_x(self, com: np.ndarray, vel: np.ndarray) -> float:
        """Forward position [m] of the apex of the ballistic flight from the robot CoM ``com``
        with velocity ``vel`` [m, m/s] (the template point's, which has the same x)."""
        _, apex, _ = predicted_apex(np.asarray(com, float) - self.offset, np.asarray(vel, float), self.run.gait.g)
        return float(apex[0])

    @property
    def mirrored(self) -> bool:
        """Whether the thrust is on the other leg than the plan's (the plan runs mirrored)."""
        return self._mirrored

    def _solve_mirrored(self, solve: Callable[[np.ndarray, np.ndarray], object],
                        apex: np.ndarray, velocity: np.ndarray) -> object:
        """``solve`` on the state mirrored to the plan's leg when the thrust is on the other
        leg; its result (a PlanStep or a tuple of them, or None) mirrored back."""
        if not self._mirrored:
            return solve(apex, velocity)
        new = solve(apex * MIRROR_Y, velocity * MIRROR_Y)
        if new is None:
            return None
        if isinstance(new, PlanStep):
            return new.mirrored()
        return tuple(step.mirrored() for step in new)  # type: ignore[attr-defined]

    def _timed_replan(self, step: str, solve: Callable[[np.ndarray, np.ndarray], object],
                      apex: np.ndarray, velocity: np.ndarray) -> object:
        """``solve(apex, velocity)``, recorded in :attr:`replans` with its wall time [s]."""
        start = time.perf_counter()
        new = self._solve_mirrored(solve, apex, velocity)
        self.replans.append({"step": step, "apex": apex.tolist(), "velocity": velocity.tolist(),
                             "ok": new is not None, "wall_time": time.perf_counter() - start})
        return new

    def _maybe_replan(self, com: np.ndarray, vel: np.ndarray) -> None:
        """At the apex before the thrust, re-solve thrust and landing from the measured state."""
        if self.replan is None or self._replanned or float(vel[2]) > 0.0:
            return
        self._replanned = True
        if self.before_replan is not None:
            self.before_replan("thrust", com, vel)
        if self.replan is None:  # the hook may have turned the re-solve off
            return
        new = self._timed_replan("thrust", self.replan, np.asarray(com, float) - self.offset, np.asarray(vel, float))
        if new is not None:
            self.thrust, self.landing = new  # type: ignore[misc]

    def _maybe_replan_landing(self, com: np.ndarray, vel: np.ndarray) -> None:
        """Once, in the jump's flight: re-solve the landing from the apex of the measured flight."""
        if self.replan_landing is None or self._landing_replanned:
            return
        self._landing_replanned = True
        if self.before_replan is not None:
            self.before_replan("landing", com, vel)
        if self.replan_landing is None:  # the hook may have turned the re-solve off
            return
        _, apex, apex_velocity = predicted_apex(np.asarray(com, float) - self.offset, np.asarray(vel, float), self.run.gait.g)
        new = self._timed_replan("landing", self.replan_landing, apex, apex_velocity)
        if new is not None:
            self.landing = new  # type: ignore[assignment]

    @classmethod
    def from_plan(
        cls, plan: object, run: SlipRunPlanner, steps_before: int = 6, offset: float | None = None,
        runup: RunUp | None = None,
    ) -> JumpPlanner:
        """Planner of ``plan``'s thrust and landing; ``offset`` [m] defaults to the gait's."""
        off = run.gait.offset if offset is None else np.array([0.0, 0.0, float(offset)])
        return cls(run, PlanStep.from_plan(plan, "thrust"), PlanStep.from_plan(plan, "landing"), steps_before, off,
                   runup=runup)

    def set_speed_target(self, speed: float | None) -> None:
        self.run.set_speed_target(speed)

    def next_label(self, index: int) -> str:
        if self.thrust_index is not None and index == self.thrust_index:
            return "thrust"
        if self.thrust_index is not None and index == self.thrust_index + 1:
            return "landing"
        return "run"

    def _step(self, label: str) -> PlanStep:
        return self.thrust if label == "thrust" else self.landing

    def stance(self, label: str, t: float, com: np.ndarray, vel: np.ndarray, foot: np.ndarray) -> StanceReference:
        if label == "run":
            return self.run.stance(label, t, com, vel, foot)
        self.run.apex_offset = self.run.next_apex_offset = 0.0  # the jump's stances aim at the plan
        if label == "landing" and self.landing_stance == "slip":
            # not run.stance: the running energy integral is for running touchdowns, and a
            # landing's is the jump's (its deficit would bias the next running steps)
            return self.run.slip_reference(com, vel, foot)
        ref = self._step(label).reference(foot, com, self.offset)
        if label == "landing" and self.aim_landing_apex:
            gs = self.run.gait
            ref = aimed_at_apex(ref, gs.tof_height + gs.com_offset + float(foot[2]), gs.g)
        return ref

    def placement(self, label: str, leg: str, t: float, com: np.ndarray, vel: np.ndarray) -> Placement | None:
        if label == "run":
            return None
        if label == "thrust":
            self._maybe_replan(com, vel)
        if label == "landing":
            self._maybe_replan_landing(com, vel)
        step = self._step(label)
        g = self.run.gait.g
        p = np.asarray(com, float) - self.offset
        dt = time_to_height(p, vel, step.touchdown_height + self.ground_height, g)
        if dt is None:
            dt = max(float(vel[2]) / g, 0.0)
        p_td, _ = ballistic(p, np.asarray(vel, float), dt, g)
        foot = p_td + step.foot_rel
        if label == "landing" and self.landing_reach != 0.0:
            heading = np.asarray(vel, float)[:2]
            speed = float(np.linalg.norm(heading))
            if speed > 0.0:
                foot[:2] += self.landing_reach * heading / speed
        foot[2] = self.ground_height
        return Placement(leg, float("nan"), float("nan"), foot, t + dt, p_td + self.offset, np.full(3, np.nan))
