"""Example 5: how often the humanoid runs, and jumps the pit, when its start is perturbed.

One run of ``ljump simulate`` follows one trajectory. This script samples many: each run gets
its own release velocity, the gait's TOF velocity plus N(0, ``--jitter``) in x and y (seeded, so
a batch repeats), and reports what happened:

1. steady running at 6 m/s for ``--duration`` seconds: completed or fell, steps, step speeds;
2. the run-jump-run over a pit of (nominal template span - 0.6 m), as in issue 8: completed,
   or where it failed (before the thrust, in the jump's flight, in the landing stance, or k
   steps after the landing), the measured span against the re-solved plan's, the torso
   pitch and pitch momentum with which the body left the thrust and the landing, and the
   pitch momentum the stances gave the body as the QP planned it against as the robot got it
   (sim.json's ``planned_angular_impulse`` and ``delivered_angular_impulse``), the ticks at
   which no QP answered and fallback torques acted, with the phase of the first, the runs
   whose late run-up reached the board by a deeper thrust (sim.json's ``replan.reach_floor``),
   and those whose thrust flew the free plan instead of the board's (``replan.on_board``),
   with where their foot came down (``takeoff_margin``).

3. with ``--robustness``: the eight cases of :mod:`ljump.sim.robustness` (controller-model
   masses +-5%, a 30 N s lateral push, +-0.3 m/s at release, +-0.3 m/s held over the
   approach), for 6 s of running and for the run-jump-run over the pit; ``--cases a,b`` runs only
   the named ones (e.g. ``--runs 0 --jumps 0 --robustness --cases approach_minus_0.3``).

Runs go to ``--workers`` processes (each simulation is single-threaded). Completion counts come
with their 95% Wilson interval (:mod:`ljump.sim.batch_stats`): 19 of 32 is 42-74%, so a change
that moves a batch by three runs has not shown anything. ``--json FILE`` keeps each run's outcome;
``--compare A.json B.json`` pairs two such batches seed by seed (exact McNemar test on the seeds
whose outcome differs, and the shift of the pitch momentum the landing leaves with, the batch's
margin: :func:`landing_spin`) and runs nothing. ``--set KEY=VALUE`` changes the jump plan's config
(as ``ljump simulate --set``) for the run-jump-runs and the robustness jumps. ``--toe-off`` and
``--model MJCF`` change the robot for every run (as in ``ljump simulate``): the feet roll onto
their toes at the ankle's stop, and a humanoid variant from ``models/build_humanoid.py --out``
(other torque limits or joint ranges), e.g. the twelfth session's stronger, wider ankles:

      python models/build_humanoid.py --torque ankle_pitch=700 --range ankle_pitch=-0.9,0.9 --out ankles.xml
      python examples/05_simulation_batches.py --runs 0 --jumps 32 --toe-off --model ankles.xml --json b.json

``--toe-off-stances run,landing`` limits the rolling feet to those stances (the thrust stays
flat-footed; ``RunnerSettings.toe_off_stances``); ``run-on`` names the running stances after
the landing only, and ``--toe-off-ramp N`` lets their feet roll later in the first N of them
(``RunnerSettings.toe_off_ramp_stances``; docs/humanoid-jump.md, sixteenth session):

      python examples/05_simulation_batches.py --runs 0 --jumps 32 --toe-off --toe-off-stances run-on --toe-off-ramp 4

``--approach-lean RAD`` pitches the torso's target forward from the sixth running stance
(``--approach-lean-from N``, 0-based) until the thrust, so that a toe-off approach reaches the
thrust leaning as a flat-footed one does (``RunnerSettings.approach_lean``; ``--approach-lean-until
N`` ends the leaning running stances before index N, the flight into the thrust still leaning,
``RunnerSettings.approach_lean_until``, thirty-fourth session), and
``--board-shift M`` moves the pit and the re-solve's board window end M further on
(``simulate_jump(board_shift=...)``; docs/humanoid-jump.md, seventeenth session):

      python examples/05_simulation_batches.py --runs 0 --jumps 32 --toe-off --toe-off-stances run,landing --approach-lean 0.4 --board-shift 0.25

``--approach-speed-error V`` releases the runs V m/s off the gait's speed and holds them there
until the landing (the robustness cases' approach_±0.3). With ``--board-with-speed-error`` the
take-off board is calibrated on that perturbed approach instead of the unperturbed one, which
takes the run-up's error out of the jump (docs/humanoid-jump.md, twenty-first session):

      python examples/05_simulation_batches.py --runs 0 --jumps 32 --approach-speed-error -0.3 --board-with-speed-error

``--landing-clearance M`` aims the landing foot's swing at a touchdown M above the ground instead
of the thrust's 3 cm (``RunnerSettings.landing_touchdown_clearance``; docs/humanoid-jump.md,
twenty-third session); ``--landing-retraction F`` lets that foot meet the ground moving back
against the CoM at F times its speed instead of the running swings' 0.5
(``RunnerSettings.landing_retraction``; twenty-eighth session). ``--tuck-height M`` ends the
thrust leg's swing through the jump's flight M above the ground instead of 0.3 m
(``RunnerSettings.jump_tuck_height``; 0.1 m in the thirtieth session's batches). ``--progress-stances
thrust,landing`` runs those jump stances' CoM references by the CoM's progress over the foot
instead of by the clock (``RunnerSettings.progress_stances``; twenty-fifth session).
``--stride-trim G [--stride-trim-cap M] [--stride-trim-raise-cap M]`` steers the approach's
flights onto the board's calibration run by their apex aims (``RunnerSettings.stride_trim_gain``
/ ``stride_trim_cap`` / ``stride_trim_raise_cap``, :class:`ljump.control.runup.RunUp`;
thirty-third and thirty-fourth sessions; a raise cap of 0: the trim only lowers).
``--runup-early N`` calibrates the take-off board N running stances after the sixth, so that a
run-up that arrives early can still take off after six (``simulate_jump(runup_early=N)``, also
in the robustness cases; thirteenth and twenty-sixth sessions). ``--steps-before N`` runs N
running stances before the thrust instead of six, the board calibrated after N
(``simulate_jump(steps_before=N)``, also in the robustness cases; the issue asks for at least
six; docs/humanoid-jump.md, thirty-eighth session).

Run:  python examples/05_simulation_batches.py [--fast] [--runs 26] [--jumps 16] [--first-seed 0] [--first-run-seed 0] [--workers 2] [--robustness [--cases NAMES]]
      [--release-offset -0.3] [--toe-off [--toe-off-stances run,landing] [--toe-off-ramp N]] [--model MJCF]
      [--approach-lean RAD [--approach-lean-from N] [--approach-lean-until N]] [--board-shift M] [--runup-early N] [--steps-before N] [--run-com-offset M] [--jump-com-offset M]
      [--approach-speed-error V [--board-with-speed-error]] [--landing-clearance M] [--landing-retraction F] [--tuck-height M] [--progress-stances LABELS] [--stride-trim G [--stride-trim-cap M] [--stride-trim-raise-cap M]] [--set KEY=VALUE ...]
      [--json FILE]
      python examples/05_simulation_batches.py --compare BASELINE.json CHANGED.json
"""

from __future__ import annotations

import argparse
import bisect
import logging
import math
import os
import statistics
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

# One BLAS/OpenMP thread per process, set before numpy and CasADi load their libraries. With
# two threads the same seed gave two different runs in fresh processes (seed 1: spans 2.31205
# and 2.31248 m, stop peaks 1057 and 676 N m; a thread-order summation's last bits, which the
# chaotic run amplifies). With one, it repeated bit for bit. Each simulation is single-threaded
# anyway, and the batch's parallelism is --workers.
for _threads in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")
os.environ.setdefault("MUJOCO_GL", "egl")

from ljump.control.running import JUMP_STANCE_LABELS, STANCE_LABELS  # noqa: E402
from ljump.control.runup import STRIDE_TRIM_CAP  # noqa: E402
from ljump.errors import ConfigError, LjumpError  # noqa: E402
from ljump.io import write_json  # noqa: E402
from ljump.sim.batch_stats import paired_comparison, paired_shift, wilson_interval  # noqa: E402

if TYPE_CHECKING:  # ljump.sim.jump loads MuJoCo: imported where a run needs it
    from ljump.sim.jump import ReplanPoint

SPEED = 6.0  # [m/s]
GAP_BELOW_SPAN = 0.6  # [m] the pit is this much narrower than the nominal template span (issue 8)
JITTER = 0.05  # [m/s] the release velocity noise of the batches' runs (--jitter's default)
LANDING_PITCH_SPLIT = 12.0  # [deg] torso pitch at the landing's liftoff that the summary splits on
#: re-solved plan span / nominal span that the summary splits on. A run-up that arrives late at
#: the take-off board gets a short plan on it. 0.93 (2.22 of 2.39 m) was read off jittered runs
#: with seeds 2000-2031: 0 of 11 shorter plans completed, 15 of 21 longer ones; on this script's
#: seeds 0-31 (--jumps 32), 2 of 5 and 18 of 27.
PLAN_SPAN_SPLIT = 0.93
#: [m] how far ahead of the CoM the landing foot met the ground that the summary splits on. The
#: landing plans its foot 3-5 cm ahead and a late foot, retracting, lands nearer or behind: of
#: 121 distinct landings in six batches (docs/humanoid-jump.md, twenty-eighth session) 34 of 51
#: completed below 2 cm, 62 of 70 at or above (Fisher's exact p = 0.006).
LANDING_REACH_SPLIT = 0.02


@dataclass(frozen=True)
class Robot:
    """The simulated robot of a batch: ``toe_off`` (the stance feet roll onto their toes at the
    ankle's stop, in every stance and in the board's calibration approach) and ``model`` (a
    humanoid variant written by ``models/build_humanoid.py --out``; None: models/humanoid.xml)."""

    toe_off: bool = False
    model: str | None = None
    #: the stance labels in which toe-off may act (``RunnerSettings.toe_off_stances``; None:
    #: the library's default, every stance)
    toe_off_stances: tuple[str, ...] | None = None
    #: the run-on stances over which the feet come to roll at the stop
    #: (``RunnerSettings.toe_off_ramp_stances``)
    toe_off_ramp: int = 0
    #: the torso target's extra forward pitch before the thrust [rad] and the running stance it
    #: starts at (``RunnerSettings.approach_lean`` / ``approach_lean_from``), and the one before
    #: which the leaning running stances end (``approach_lean_until``; None: the thrust)
    approach_lean: float = 0.0
    approach_lean_from: int = 5
    approach_lean_until: int | None = None
    #: the pit and the board window's end this much further from the calibrated board [m]
    #: (``simulate_jump(board_shift=...)``)
    board_shift: float = 0.0
    #: the board calibrated this many running stances after the sixth, so that an approach that
    #: arrives early may take off sooner (``simulate_jump(runup_early=...)``; 0, as the library's
    #: ``RUNUP_EARLY``: the six-stance board)
    runup_early: int = 0
    #: running stances before the thrust, the board calibrated after them
    #: (``simulate_jump(steps_before=...)``; the library's ``STEPS_BEFORE``, 6)
    steps_before: int = 6
    #: the robot's CoM above the template point in the steady runs and in the jumps' running
    #: stances [m] (None: ``steady_com_offset(toe_off)`` and ``JUMP_COM_OFFSET`` of ljump.sim.plans)
    run_com_offset: float | None = None
    jump_com_offset: float | None = None
    #: [m/s] the runs are released this far off the gait's speed and aim there until the jump's
    #: landing (``RunnerSettings.approach_speed_error``; the robustness cases' approach_±0.3)
    approach_speed_error: float = 0.0
    #: the take-off board calibrated on the approach with that error
    #: (``simulate_jump(board_with_speed_error=True)``)
    board_with_speed_error: bool = False
    #: the landing swing's planned touchdown height above the ground [m]
    #: (``RunnerSettings.landing_touchdown_clearance``; None: the thrust's)
    landing_clearance: float | None = None
    #: the landing swing's touchdown retraction (``RunnerSettings.landing_retraction``; None: the
    #: running swings')
    landing_retraction: float | None = None
    #: the jump stances whose reference runs by the CoM's progress over the foot
    #: (``RunnerSettings.progress_stances``; docs/humanoid-jump.md, twenty-fifth session)
    progress_stances: tuple[str, ...] = ()
    #: the thrust leg's sole height above the ground at the end of its swing in the jump's
    #: flight [m] (``RunnerSettings.jump_tuck_height``; None: the library's 0.3)
    tuck_height: float | None = None
    #: the approach's stride trim (``RunnerSettings.stride_trim_gain`` [m/m], ``stride_trim_cap`` [m],
    #: ``stride_trim_raise_cap`` [m]; None: the lowering cap)
    stride_trim: float = 0.0
    stride_trim_cap: float = STRIDE_TRIM_CAP
    stride_trim_raise_cap: float | None = None

    def settings(self) -> Any:
        """The state machine's settings for this robot."""
        from ljump.control.running import RunnerSettings

        fields: dict[str, Any] = {
            "toe_off_ramp_stances": self.toe_off_ramp, "approach_lean": self.approach_lean,
            "approach_lean_from": self.approach_lean_from, "approach_lean_until": self.approach_lean_until,
            "approach_speed_error": self.approach_speed_error,
            "landing_touchdown_clearance": self.landing_clearance, "landing_retraction": self.landing_retraction,
            "progress_stances": self.progress_stances,
            "stride_trim_gain": self.stride_trim, "stride_trim_cap": self.stride_trim_cap,
            "stride_trim_raise_cap": self.stride_trim_raise_cap,
        }
        if self.tuck_height is not None:
            fields["jump_tuck_height"] = self.tuck_height
        if self.toe_off_stances is not None:
            fields["toe_off_stances"] = self.toe_off_stances
        return RunnerSettings(**fields)


def _labels(text: str) -> tuple[str, ...]:
    """A comma-separated list of stance labels as a tuple (blanks dropped)."""
    return tuple(x.strip() for x in text.split(",") if x.strip())


def _ankle_stops(joint_stops: dict[str, dict[str, float]]) -> tuple[float, float]:
    """The ankle-pitch range stops of one run (a joint limit, not an actuator: issue 8, item 4):
    the larger of the two peaks [N m] and the two impulses' sum [N m s]. The peak is one tick's,
    so a foot strike can set it; the impulse says how much the stops did over the run."""
    ankles = [joint_stops.get(f"{side}_ankle_pitch", {}) for side in ("right", "left")]
    return max(a.get("peak_torque", 0.0) for a in ankles), sum(a.get("impulse", 0.0) for a in ankles)


def steady_run(seed: int, jitter: float, duration: float, offset: float = 0.0, robot: Robot = Robot()) -> dict[str, Any]:
    """One steady run from a perturbed release (``offset`` [m/s] added to its forward speed)."""
    logging.disable(logging.WARNING)
    from ljump.sim.jump import load_models, run_simulation, run_summary, running_gains
    from ljump.sim.plans import running_gait
    from ljump.sim.robustness import jittered_release

    gait = running_gait(SPEED, com_offset=robot.run_com_offset, toe_off=robot.toe_off)
    release = jittered_release(gait, seed, jitter, offset + robot.approach_speed_error)
    result = run_simulation(gait, duration=duration, release_velocity=release,
                            gains=running_gains(robot.toe_off), models=load_models(None, robot.model),
                            settings=robot.settings())
    doc = run_summary(result)  # the sim.json document, as jump_run reads its own
    steps = doc["steps"]
    return {"seed": seed, "fell": result.sim.fell, "steps": len(result.steps),
            "speeds": doc["step_speeds"][2:],  # after the release transient
            "fallback_ticks": result.sim.qp_failures,
            "ankle_stop_impulse": _ankle_stops(doc["joint_stops"])[1],
            # each touchdown: how far the foot landed ahead of the CoM [m] and the torso's pitch [rad]
            "reach": [float(st["position"][0] - st["touchdown_com"][0]) for st in steps],
            "torso_pitch": [float(st["touchdown_torso_pitch"]) for st in steps],
            # ... how late it came after the placement's predicted time [ms], and by how much
            # the liftoff fell short of its stance reference's vertical velocity [m/s]
            "late_ms": [_late_ms(st) for st in steps],
            "liftoff_vz_shortfall": [float(st["reference_liftoff_velocity"][2] - st["liftoff_velocity"][2]) for st in steps]}


def _late_ms(step: dict[str, Any]) -> float:
    """How late a sim.json step's touchdown came after its planned time [ms] (NaN: no plan)."""
    return 1e3 * (step["touchdown_time"] - step["planned_touchdown_time"])


def _plan_config(overrides: tuple[str, ...]) -> Any:
    """The jump plan's config: the default with ``--set`` overrides (None: the default)."""
    from ljump.config import load_config

    return load_config(None, list(overrides)) if overrides else None


def jump_run(seed: int, jitter: float, overrides: tuple[str, ...] = (), robot: Robot = Robot(),
             before_replan: Callable[[ReplanPoint], None] | None = None) -> dict[str, Any]:
    """One run-jump-run over the pit from a perturbed release; its outcome. ``overrides``:
    config ``KEY=VALUE`` strings for the jump plan (``--set``). ``before_replan``: called at
    the jump's thrust and landing re-solves (:func:`ljump.sim.jump.run_simulation`'s, the jump's
    run only; examples/08 forks the run there)."""
    logging.disable(logging.WARNING)
    from ljump.sim.jump import simulate_jump
    from ljump.sim.plans import jump_plan
    from ljump.sim.robustness import jittered_release

    setup = jump_plan(SPEED, _plan_config(overrides), com_offset=robot.jump_com_offset)
    gap = setup.template_span - GAP_BELOW_SPAN
    tof_height = float(setup.result.gait.tof_position[2])  # the nominal plan's apex (template point) [m]
    try:
        release = jittered_release(setup.gait, seed, jitter, robot.approach_speed_error)
        result, doc = simulate_jump(SPEED, gap=gap, setup=setup, release_velocity=release,
                                    toe_off=robot.toe_off, model_file=robot.model, settings=robot.settings(),
                                    board_shift=robot.board_shift, board_with_speed_error=robot.board_with_speed_error,
                                    runup_early=robot.runup_early, steps_before=robot.steps_before,
                                    before_replan=before_replan)
    except LjumpError as exc:  # recorded as this run's outcome; the batch goes on
        return {"seed": seed, "outcome": "stopped by an error", "error": f"{type(exc).__name__}: {exc}", "span": None,
                "plan": None, "nominal_plan": None, "board_lead": None, "approach_apex": None, "plan_tof_height": tof_height,
                "cleared": None, "gap": gap,
                "rotation": {}, "touchdown": {}, "thrust_index": None, "reach_floor": None, "on_board": None,
                "takeoff_margin": None, "replan_error": None, "ankle_stop_peak": None,
                "ankle_stop_impulse": None, "run_on_late_ms": [], "pitch_impulse": {},
                "fallback_ticks": None, "first_fallback": None}
    labels = [s.label for s in result.steps]
    if not result.sim.fell:
        outcome = "completed"
    elif "thrust" not in labels:
        outcome = "fell before the thrust"
    elif "landing" not in labels:  # a step is recorded at its liftoff
        in_landing = result.labels[-1] == "landing" and result.phase[-1] == "stance"
        outcome = "fell in the landing stance" if in_landing else "fell in the jump's flight"
    else:
        outcome = f"fell {len(labels) - labels.index('landing') - 1} steps after the landing"
    # how the body left the ground in the jump's two stances: its torso pitch [deg] and pitch
    # momentum [kg m²/s] as the flight after the thrust and after the landing began
    rotation = {}
    touchdown = {}  # how each jump stance began
    for step in doc["steps"]:
        if step["label"] in JUMP_STANCE_LABELS and "liftoff_torso_pitch" in step:
            rotation[step["label"]] = (math.degrees(step["liftoff_torso_pitch"]), step["liftoff_angular_momentum"][1])
            touchdown[step["label"]] = {
                "pitch": math.degrees(step["touchdown_torso_pitch"]),  # torso [deg]
                "k_y": step["touchdown_angular_momentum"][1],  # pitch momentum [kg m²/s]
                "speed": step["touchdown_velocity"][0],  # forward [m/s]
                "reach": step["position"][0] - step["touchdown_com"][0],  # foot ahead of the CoM [m]
                "height": step["touchdown_com"][2] - step["position"][2],  # CoM above the foot [m]
            }
    # how far before the take-off board the approach's last flight peaked [m]
    replan = doc.get("replan") or {}
    apexes = [a["apex"] for a in replan.get("apex") or [] if a.get("step") == "thrust"]
    board = doc["plan"]["board_x"]
    board_lead = None if not apexes or board is None else board - apexes[0][0]
    # the height of that apex (template point, robot CoM - PLAN_OFFSET) the thrust was
    # re-solved from: the higher it is, the shorter the plan (examples/06_approach_apex.py)
    approach_apex = apexes[0][2] if apexes else None
    stop_peak, stop_impulse = _ankle_stops(doc["joint_stops"])
    # where the first tick came whose QPs (rigid and recovery) both failed, so fallback torques
    # acted (docs/humanoid-jump.md, sixteenth session)
    failed = [i for i, ok in enumerate(result.sim.qp_ok) if not ok]
    first_fallback = None
    if failed:
        label = result.labels[failed[0]]
        if label == "run":
            label = "run-on" if "landing" in result.labels[:failed[0]] else "approach"
        first_fallback = f"{label} {result.phase[failed[0]]}"
    # the pitch momentum each stance gave the body, as the QP planned it and as the robot got it
    # [kg m²/s]: the running stances' medians, the thrust's and the landing's own
    pitch_impulse: dict[str, list[float]] = {}
    for label in STANCE_LABELS:
        pairs = [(st["planned_angular_impulse"][1], st["delivered_angular_impulse"][1])
                 for st in doc["steps"] if st["label"] == label and "planned_angular_impulse" in st]
        pairs = [p for p in pairs if all(math.isfinite(x) for x in p)]
        if pairs:
            pitch_impulse[label] = [statistics.median(p[0] for p in pairs), statistics.median(p[1] for p in pairs)]
    return {"seed": seed, "outcome": outcome, "span": doc["measured_span"], "plan": doc["template_span"],
            "nominal_plan": doc["plan"]["template_span"], "board_lead": board_lead, "approach_apex": approach_apex,
            "plan_tof_height": tof_height,
            "cleared": doc["cleared_gap"], "gap": gap, "rotation": rotation, "touchdown": touchdown,
            "thrust_index": (doc["runup"] or {}).get("thrust_index"),  # running steps before the thrust
            # [m] the thrust's CoM floor lowered so a late run-up's plan reaches the board (or None)
            "reach_floor": replan.get("reach_floor"),
            # whether the re-solved thrust put its foot on the board (False: the free plan was
            # taken, the board out of its reach or its plan short), and where the foot came down:
            # the pit's near edge minus the thrust foot [m] (None: no thrust stance completed)
            "on_board": replan.get("on_board"), "takeoff_margin": doc.get("takeoff_margin"),
            "replan_error": replan.get("error"),  # e.g. IPOPT's status and the board's violation
            "ankle_stop_peak": stop_peak, "ankle_stop_impulse": stop_impulse,
            # how late each running touchdown after the landing came [ms] (docs/humanoid-jump.md,
            # thirteenth and fourteenth sessions)
            "run_on_late_ms": [_late_ms(st) for st in doc["steps"][labels.index("landing") + 1:]] if "landing" in labels else [],
            "pitch_impulse": pitch_impulse,
            "fallback_ticks": int(doc["qp_failures"]), "first_fallback": first_fallback}


def _robustness_cases(names: str | None) -> list[str]:
    """The robustness cases to run: all of them, or the comma-separated ``names``; a
    ConfigError if one is not a case or none is named."""
    from ljump.sim.robustness import ROBUSTNESS_CASES

    if names is None:
        return list(ROBUSTNESS_CASES)
    chosen = [n.strip() for n in names.split(",") if n.strip()]
    if not chosen or any(n not in ROBUSTNESS_CASES for n in chosen):
        raise ConfigError(f"cases={names!r} is not allowed: expected comma-separated names among "
                          f"{','.join(ROBUSTNESS_CASES)}")
    return chosen


def robustness(case: str, jump: bool, overrides: tuple[str, ...] = (), robot: Robot = Robot()) -> dict[str, Any]:
    """One robustness case, steady (6 s) or the run-jump-run over the pit; the key outcomes."""
    logging.disable(logging.WARNING)
    from ljump.sim.plans import jump_plan
    from ljump.sim.robustness import robustness_check

    if jump:
        setup = jump_plan(SPEED, _plan_config(overrides), com_offset=robot.jump_com_offset)
        doc = robustness_check(case, jump=setup, gap=setup.template_span - GAP_BELOW_SPAN, speed=SPEED,
                               toe_off=robot.toe_off, model_file=robot.model, settings=robot.settings(),
                               board_shift=robot.board_shift, runup_early=robot.runup_early,
                               steps_before=robot.steps_before)
    else:
        doc = robustness_check(case, duration=6.0, speed=SPEED, toe_off=robot.toe_off, model_file=robot.model,
                               settings=robot.settings(), com_offset=robot.run_com_offset)
    return {"case": case, "jump": jump, "fell": doc["fell"], "steps": len(doc["steps"]),
            "cleared": doc.get("cleared_gap"), "span": doc.get("measured_span"), "drift": doc["lateral_drift"],
            "runup": doc.get("runup"), "approach_speed": doc.get("approach_speed"),
            "landing_margin": doc.get("landing_margin"), "reach_floor": (doc.get("replan") or {}).get("reach_floor")}


def _ankle_pitch_limit(model_file: str | None = None) -> float:
    """The ankle-pitch motors' torque limit [N m], from the model (or its variant ``model_file``)."""
    from ljump.sim.model import load_mujoco

    model, _ = load_mujoco(model_file)
    return float(model.actuator("right_ankle_pitch").ctrlrange[1])


def _print_timing(runs: list[dict[str, Any]], skip: int = 2, late: float = 40.0) -> None:
    """How late the steady runs' touchdowns came (after the first ``skip``, the release
    transient), and how short of their stance reference's vertical velocity the stances lifted
    off, for the completed and the fallen runs apart. A flight that starts short of its vertical
    speed is short, and the swing foot meets the ground after the planned time."""
    for name, group in (("completed", [r for r in runs if not r["fell"]]), ("fell", [r for r in runs if r["fell"]])):
        lates = [ms for r in group for ms in r["late_ms"][skip:] if math.isfinite(ms)]
        shortfalls = [v for r in group for v in r["liftoff_vz_shortfall"][skip:] if math.isfinite(v)]
        if not lates or not shortfalls:
            continue
        print(f"  touchdowns of the {name} runs: {statistics.median(lates):+.0f} ms late (median), "
              f"{sum(ms > late for ms in lates)} of {len(lates)} more than {late:.0f} ms; liftoffs "
              f"{statistics.median(shortfalls):.2f} m/s short of the reference's vertical speed (median)")


def _print_split(jumps: list[dict[str, Any]], value: Callable[[dict[str, Any]], float], threshold: float,
                 describe: Callable[[str], str]) -> None:
    """How many of ``jumps`` completed with ``value`` below ``threshold``, and at or above it."""
    for name, below in (("below", True), ("at or above", False)):
        group = [j for j in jumps if (value(j) < threshold) == below]
        done_jumps = sum(j["outcome"] == "completed" for j in group)
        print(f"  {describe(name)}: {done_jumps} of {len(group)} completed")


def add_robot_flags(ap: argparse.ArgumentParser) -> None:
    """The flags that set up the simulated robot and its approach (a :class:`Robot`, by
    :func:`robot_from_args`); examples/07 takes them too, so that it traces a seed of any batch."""
    ap.add_argument("--toe-off", action="store_true",
                    help="the stance feet roll onto their toes at the ankle's stop, in every run (ljump simulate --toe-off)")
    ap.add_argument("--toe-off-stances", metavar="LABELS", default=None,
                    help="with --toe-off: the stances whose feet may roll, from run,thrust,landing,run-on "
                         "(default all; e.g. run,landing: the thrust flat-footed; run-on: the running stances "
                         "after the landing only)")
    ap.add_argument("--toe-off-ramp", type=int, default=0, metavar="N",
                    help="with --toe-off: after the landing the feet roll later, at the ankle's stop from the "
                         "N-th running stance on (RunnerSettings.toe_off_ramp_stances; default 0: at once)")
    ap.add_argument("--approach-lean", type=float, default=0.0, metavar="RAD",
                    help="the torso target's extra forward pitch from the running stance --approach-lean-from "
                         "on until the thrust (RunnerSettings.approach_lean; e.g. 0.4 behind a toe-off approach)")
    ap.add_argument("--approach-lean-from", type=int, default=5, metavar="N",
                    help="the 0-based running stance the approach lean starts at (default 5: the sixth)")
    ap.add_argument("--approach-lean-until", type=int, default=None, metavar="N",
                    help="the leaning running stances end before this 0-based index; the flight into the thrust "
                         "still leans (RunnerSettings.approach_lean_until; default: every one until the thrust)")
    ap.add_argument("--board-shift", type=float, default=0.0, metavar="M",
                    help="the pit and the re-solve's board window end this much further from the calibrated "
                         "board [m] (simulate_jump(board_shift=...); default 0)")
    ap.add_argument("--runup-early", type=int, default=0, metavar="N",
                    help="calibrate the take-off board N running stances after the sixth, so an approach that "
                         "arrives early can still take off after six (simulate_jump(runup_early=N); default 0)")
    ap.add_argument("--steps-before", type=int, default=6, metavar="N",
                    help="running stances before the thrust, the take-off board calibrated after them "
                         "(simulate_jump(steps_before=N); default 6, the issue's least)")
    ap.add_argument("--run-com-offset", type=float, default=None, metavar="M",
                    help="the steady runs' CoM above the template point [m] (default: 0 on flat feet, 0.03 "
                         "with --toe-off; 0.03 gives the seventeenth session's flat-footed steady running)")
    ap.add_argument("--jump-com-offset", type=float, default=None, metavar="M",
                    help="the same in the jumps' running stances [m] (default: JUMP_COM_OFFSET, 0.03)")
    ap.add_argument("--approach-speed-error", type=float, default=0.0, metavar="V",
                    help="release the runs V m/s off the gait's speed and hold the aim there until the jump's "
                         "landing (RunnerSettings.approach_speed_error; the robustness cases' approach_+-0.3)")
    ap.add_argument("--landing-retraction", type=float, default=None, metavar="F",
                    help="the landing swing's foot meets the ground moving back against the CoM at F times "
                         "its speed (RunnerSettings.landing_retraction; default: the running swings' 0.5)")
    ap.add_argument("--landing-clearance", type=float, default=None, metavar="M",
                    help="the landing swing aims its touchdown M above the ground "
                         "(RunnerSettings.landing_touchdown_clearance; default: the thrust's 3 cm)")
    ap.add_argument("--tuck-height", type=float, default=None, metavar="M",
                    help="the thrust leg ends its swing through the jump's flight M above the ground "
                         "(RunnerSettings.jump_tuck_height; default 0.3)")
    ap.add_argument("--progress-stances", default="", metavar="LABELS",
                    help="the jump stances (thrust,landing) whose CoM reference runs by the CoM's progress over "
                         "the foot instead of by the clock (RunnerSettings.progress_stances; default: none)")
    ap.add_argument("--stride-trim", type=float, default=0.0, metavar="G",
                    help="the approach's flights aim G [m/m] times their apex's lead over the board's calibration "
                         "run, per flight left, lower (RunnerSettings.stride_trim_gain; default 0: no trim)")
    ap.add_argument("--stride-trim-cap", type=float, default=STRIDE_TRIM_CAP, metavar="M",
                    help="the stride trim's largest lowering of an apex aim [m] (RunnerSettings.stride_trim_cap; "
                         f"default {STRIDE_TRIM_CAP})")
    ap.add_argument("--stride-trim-raise-cap", type=float, default=None, metavar="M",
                    help="the stride trim's largest raise of an apex aim [m] (RunnerSettings.stride_trim_raise_cap; "
                         "default: the lowering cap; 0: the trim only lowers)")
    ap.add_argument("--board-with-speed-error", action="store_true",
                    help="with --approach-speed-error: calibrate the take-off board on the perturbed approach "
                         "(simulate_jump(board_with_speed_error=True)), which takes the run-up's error out")
    ap.add_argument("--model", metavar="MJCF", default=None,
                    help="a humanoid variant written by 'python models/build_humanoid.py --out' (ljump simulate --model)")


def robot_from_args(args: argparse.Namespace, *, jump_only: bool = False) -> Robot:
    """The :class:`Robot` of the :func:`add_robot_flags` flags; a one-line ConfigError naming
    the flag, its value and what is allowed for a bad value or combination, before any
    simulation (a missing model, an unknown stance label, a bad lean, board shift, run-up
    count or CoM offset). ``jump_only``: the caller runs only jumps (examples/07 and 08), so
    the steady runs' ``--run-com-offset`` is refused rather than ignored."""
    from ljump.control.running import MAX_APPROACH_SPEED_ERROR, TOE_OFF_LABELS, RunnerSettings
    from ljump.sim.jump import board_layout, check_runup_early, check_steps_before, load_models
    from ljump.sim.plans import check_com_offset

    try:  # RunnerSettings' own bound, with the flag's name
        RunnerSettings(approach_speed_error=args.approach_speed_error)
    except ConfigError:
        raise ConfigError(f"--approach-speed-error={args.approach_speed_error!r} is not allowed: expected a speed "
                          f"within ±{MAX_APPROACH_SPEED_ERROR} m/s (RunnerSettings.approach_speed_error)") from None
    if jump_only and args.run_com_offset is not None:
        raise ConfigError(f"--run-com-offset={args.run_com_offset!r} is not allowed: only jumps run here "
                          "(their running stances take --jump-com-offset)")
    if args.model is not None:
        load_models(None, args.model)
    stances = None
    if args.toe_off_stances is not None:
        if not args.toe_off:
            raise ConfigError(f"--toe-off-stances={args.toe_off_stances!r} is not allowed without --toe-off")
        stances = _labels(args.toe_off_stances)
        if not stances:
            raise ConfigError(f"toe-off-stances={args.toe_off_stances!r} is not allowed: expected labels among "
                              f"{','.join(TOE_OFF_LABELS)}")
    if args.toe_off_ramp != 0 and not args.toe_off:
        raise ConfigError(f"--toe-off-ramp={args.toe_off_ramp!r} is not allowed without --toe-off")
    if args.board_with_speed_error and args.approach_speed_error == 0.0:
        raise ConfigError("board-with-speed-error is not allowed with approach-speed-error=0.0: expected a nonzero "
                          "--approach-speed-error (the board is calibrated on the approach with it)")
    robot = Robot(toe_off=args.toe_off, model=args.model, toe_off_stances=stances, toe_off_ramp=args.toe_off_ramp,
                  approach_lean=args.approach_lean, approach_lean_from=args.approach_lean_from,
                  approach_lean_until=args.approach_lean_until,
                  board_shift=args.board_shift, runup_early=args.runup_early,
                  steps_before=args.steps_before, run_com_offset=args.run_com_offset,
                  jump_com_offset=args.jump_com_offset, approach_speed_error=args.approach_speed_error,
                  board_with_speed_error=args.board_with_speed_error, landing_clearance=args.landing_clearance,
                  landing_retraction=args.landing_retraction, tuck_height=args.tuck_height,
                  progress_stances=_labels(args.progress_stances), stride_trim=args.stride_trim,
                  stride_trim_cap=args.stride_trim_cap, stride_trim_raise_cap=args.stride_trim_raise_cap)
    robot.settings()  # an unknown label or a bad lean or trim
    board_layout(0.0, robot.board_shift)
    check_runup_early(robot.runup_early)
    check_steps_before(robot.steps_before)
    for offset in (robot.run_com_offset, robot.jump_com_offset):
        if offset is not None:
            check_com_offset(offset)
    return robot


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=26, help="steady runs")
    ap.add_argument("--jumps", type=int, default=16, help="run-jump-runs over the pit")
    ap.add_argument("--duration", type=float, default=6.0, help="steady run length [s]")
    ap.add_argument("--jitter", type=float, default=JITTER, help="release velocity noise, std [m/s]")
    ap.add_argument("--first-seed", type=int, default=0, help="seed of the first run-jump-run (the rest follow)")
    ap.add_argument("--first-run-seed", type=int, default=0, help="seed of the first steady run (the rest follow)")
    ap.add_argument("--release-offset", type=float, default=0.0,
                    help="added to the steady runs' release speed [m/s] (e.g. -0.3: a slow start)")
    add_robot_flags(ap)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--robustness", action="store_true", help="also the robustness cases (16 simulations)")
    ap.add_argument("--cases", metavar="NAMES", default=None,
                    help="with --robustness: only these cases, comma-separated (ljump.sim.robustness.ROBUSTNESS_CASES), "
                         "each steady and jumped; e.g. approach_minus_0.3,nominal")
    ap.add_argument("--fast", action="store_true", help="2 short steady runs, no jump (for the tests)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override for the jump plan, as in 'ljump simulate --set' (repeatable), "
                         "e.g. landing.bounds.theta=[0.15,0.785]")
    ap.add_argument("--json", metavar="FILE", help="also write every run's outcome to FILE (for --compare)")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="pair two --json batches seed by seed; runs nothing")
    args = ap.parse_args(argv)
    if args.compare:
        return compare(*args.compare)
    if args.fast:
        args.runs, args.jumps, args.duration = 2, 0, 1.0
    overrides = tuple(args.set)
    _plan_config(overrides)  # a bad key or value stops here, before any simulation
    if args.robustness and args.approach_speed_error != 0.0:
        print(f"error: approach-speed-error={args.approach_speed_error!r} is not allowed with --robustness: "
              "expected 0 (the robustness cases set their own speed errors)", file=sys.stderr)
        return 2
    if args.cases is not None and not args.robustness:
        print(f"error: cases={args.cases!r} is not allowed without --robustness: expected --robustness too",
              file=sys.stderr)
        return 2
    try:
        robot = robot_from_args(args)  # a bad robot flag stops here, before any simulation
        cases = _robustness_cases(args.cases) if args.robustness else []  # so does an unknown case
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2

    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        run_seeds = range(args.first_run_seed, args.first_run_seed + args.runs)
        runs = list(pool.map(steady_run, run_seeds, [args.jitter] * args.runs, [args.duration] * args.runs,
                             [args.release_offset] * args.runs, [robot] * args.runs))
        jumps = list(pool.map(jump_run, range(args.first_seed, args.first_seed + args.jumps), [args.jitter] * args.jumps,
                              [overrides] * args.jumps, [robot] * args.jumps))
        checks: list[dict[str, Any]] = []
        if cases:
            runs_of = [(c, j) for j in (False, True) for c in cases]
            checks = list(pool.map(robustness, [c for c, _ in runs_of], [j for _, j in runs_of],
                                   [overrides] * len(runs_of), [robot] * len(runs_of)))

    print(f"steady running at {SPEED:g} m/s for {args.duration:g} s, release jitter {args.jitter:g} m/s, "
          f"release offset {args.release_offset:+g} m/s, approach speed error {args.approach_speed_error:+g} m/s"
          f"{' (the board calibrated with it)' if args.board_with_speed_error else ''}, "
          f"{'toe-off' if args.toe_off else 'flat feet'}, "
          f"model {args.model or 'models/humanoid.xml'}")
    for r in runs:
        sp = ", ".join(f"{v:.2f}" for v in r["speeds"])
        print(f"  seed {r['seed']:3d}: {'FELL' if r['fell'] else 'completed'} after {r['steps']} steps; "
              f"fallback ticks {r['fallback_ticks']}; ankle stops {r['ankle_stop_impulse']:.0f} N m s; "
              f"step speeds [m/s] {sp}")
        if r["fell"]:
            last = ", ".join(f"{x:+.2f} m / {p:.2f} rad / {ms:+.0f} ms"
                             for x, p, ms in zip(r["reach"][-4:], r["torso_pitch"][-4:], r["late_ms"][-4:]))
            print(f"            last touchdowns, foot ahead of the CoM / torso pitch / late: {last}")
    done = [r for r in runs if not r["fell"]]
    all_speeds = [v for r in runs for v in r["speeds"]]
    if runs:
        print(f"  completed {len(done)} of {len(runs)} ({_interval(len(done), len(runs))}); median step speed "
              f"{statistics.median(all_speeds) if all_speeds else float('nan'):.2f} m/s; median ankle-stop "
              f"impulse {statistics.median(r['ankle_stop_impulse'] for r in runs):.0f} N m s per run")
        fell = [r for r in runs if r["fell"] and r["reach"]]
        if fell:
            # the late swing of docs/humanoid-jump.md (thirteenth session): a foot behind the body
            behind = sum(min(r["reach"][-3:]) < 0.0 for r in fell)
            print(f"  of the {len(fell)} that fell, {behind} landed a foot behind the CoM in their last 3 touchdowns")
        _print_timing(runs)
    if jumps:
        print(f"run-jump-run over a {jumps[0]['gap']:.3f} m pit" + (f", plan config --set {' '.join(overrides)}" if overrides else ""))
        for j in jumps:
            span = "-" if j["span"] is None else f"{j['span']:.3f} m (plan {j['plan']:.3f} m)"
            rot = "; ".join(f"{k} liftoff pitch {p:.0f} deg, k_y {ky:.0f} kg m²/s" for k, (p, ky) in j["rotation"].items())
            error = f"; {j['error']}" if "error" in j else ""
            stop = "" if j["ankle_stop_peak"] is None else (
                f"; ankle stop {j['ankle_stop_peak']:.0f} N m, {j['ankle_stop_impulse']:.0f} N m s")
            late = ", ".join(f"{ms:+.0f}" for ms in j["run_on_late_ms"])
            run_on = f"; run-on touchdowns late by {late} ms" if late else ""
            print(f"  seed {j['seed']:3d}: {j['outcome']}; span {span}; cleared {j['cleared']}; {rot}{stop}{run_on}{error}")
        counts: dict[str, int] = {}
        for j in jumps:
            counts[j["outcome"]] = counts.get(j["outcome"], 0) + 1
        print("  " + "; ".join(f"{n} {k}" for k, n in sorted(counts.items(), key=lambda kv: -kv[1])))
        completed = counts.get("completed", 0)
        print(f"  completed {completed} of {len(jumps)} ({_interval(completed, len(jumps))})")
        stop_peaks = [j["ankle_stop_peak"] for j in jumps if j["outcome"] == "completed"]
        if stop_peaks:
            impulses = [j["ankle_stop_impulse"] for j in jumps if j["outcome"] == "completed"]
            print(f"  the ankle-pitch range stops peaked at {statistics.median(stop_peaks):.0f} N m (median; "
                  f"{min(stop_peaks):.0f}-{max(stop_peaks):.0f}) in the completed runs; the ankle motors' limit is "
                  f"{_ankle_pitch_limit(args.model):.0f} N m. Their impulse, both ankles: "
                  f"{statistics.median(impulses):.0f} N m s (median; {min(impulses):.0f}-{max(impulses):.0f})")
        # The run-up chooses the thrust's stance (ljump.control.runup): how many running steps came first.
        before: dict[int, int] = {}
        for j in jumps:
            if j["thrust_index"] is not None:
                before[j["thrust_index"]] = before.get(j["thrust_index"], 0) + 1
        if before:
            print("  the thrust came after " + ", ".join(f"{k} running steps in {n}" for k, n in sorted(before.items())))
        # The run-up decides some runs before the jump: a late one gets a short plan on the board.
        leads = [j["board_lead"] for j in jumps if j["board_lead"] is not None]
        if len(leads) > 1:
            print(f"  the approach's last flight peaked {min(leads):.2f}-{max(leads):.2f} m before the take-off board "
                  f"(sd {statistics.stdev(leads):.2f} m)")
        # A late run-up's board reached by a deeper thrust (ljump.sim.plans.REACH_FLOORS)
        deeper = [j for j in jumps if j.get("reach_floor") is not None]
        if deeper:
            floors = ", ".join(f"{f:g} m in {sum(j['reach_floor'] == f for j in deeper)}"
                               for f in sorted({j["reach_floor"] for j in deeper}, reverse=True))
            print(f"  the thrust's CoM floor was lowered to reach the board in {len(deeper)} runs ({floors}); "
                  f"{sum(j['outcome'] == 'completed' for j in deeper)} of them completed")
        # A run-up whose board the re-solve could not reach (or whose on-board plan was short)
        # flies the free plan: where its foot came down against the pit.
        off_board = [j for j in jumps if j.get("on_board") is False]
        if off_board:
            margins = sorted(j["takeoff_margin"] for j in off_board if j.get("takeoff_margin") is not None)
            where = (f"; its foot {margins[0]:+.2f} to {margins[-1]:+.2f} m before the pit" if margins else "")
            print(f"  the thrust flew the free plan, not the board's, in {len(off_board)} runs "
                  f"({sum(j['outcome'] == 'completed' for j in off_board)} completed){where}")
        apexes = [j["approach_apex"] for j in jumps if j["approach_apex"] is not None]
        if apexes:
            print(f"  the thrust was re-solved from an apex {statistics.median(apexes):.3f} m high (template point, "
                  f"median; {min(apexes):.3f}-{max(apexes):.3f}); the nominal plan's is {jumps[0]['plan_tof_height']:.3f} m")
        planned = [j for j in jumps if j["plan"] is not None]
        _print_split(planned, lambda j: j["plan"] / j["nominal_plan"], PLAN_SPAN_SPLIT,
                     lambda name: f"re-solved plan {name} {PLAN_SPAN_SPLIT:g} of the nominal span")
        touched = [j for j in jumps if "landing" in j["touchdown"]]
        _print_split(touched, lambda j: j["touchdown"]["landing"]["reach"], LANDING_REACH_SPLIT,
                     lambda name: f"landing foot {name} {100 * LANDING_REACH_SPLIT:g} cm ahead of the CoM at its touchdown")
        # The landing stance decides most runs: the torso pitch with which the body leaves it.
        landed = [j for j in jumps if "landing" in j["rotation"]]
        _print_split(landed, lambda j: j["rotation"]["landing"][0], LANDING_PITCH_SPLIT,
                     lambda name: f"landing liftoff torso pitch {name} {LANDING_PITCH_SPLIT:g} deg")
        for name, group in (("completed", [j for j in landed if j["outcome"] == "completed"]),
                            ("fell after the landing", [j for j in landed if j["outcome"] != "completed"])):
            if group:
                def mean(key: str, group: list[dict[str, Any]] = group) -> float:
                    return statistics.mean(j["touchdown"]["landing"][key] for j in group)
                print(f"  {name} ({len(group)}): at the landing touchdown {mean('speed'):.2f} m/s, "
                      f"k_y {mean('k_y'):.1f} kg m²/s, CoM {mean('height'):.3f} m above the foot; "
                      f"at its liftoff k_y {statistics.mean(j['rotation']['landing'][1] for j in group):.1f} kg m²/s (means)")
        if landed:
            print("  " + spin_bins_line(jumps))
        # The pitch momentum the thrust hands the jump's flight (conserved there): 4.5 kg m²/s
        # (median) behind a flat-footed approach, 17-18 behind a toe-off one (docs/humanoid-jump.md,
        # fifteenth session)
        spins = [j["rotation"]["thrust"][1] for j in jumps if "thrust" in j["rotation"]]
        if spins:
            print(f"  the thrust lifted off with {statistics.median(spins):.1f} kg m²/s of pitch momentum (median of "
                  f"{len(spins)}; {min(spins):.1f}-{max(spins):.1f})")
        # Spin the controller chose, or spin the robot took: the QP's planned pitch impulse of
        # each stance against the one the robot got (docs/humanoid-jump.md, sixteenth session)
        parts = []
        for label, name in (("run", "running stances"), ("thrust", "thrust"), ("landing", "landing")):
            pairs = [j["pitch_impulse"][label] for j in jumps if label in j.get("pitch_impulse", {})]
            if pairs:
                parts.append(f"{name} {statistics.median(p[0] for p in pairs):+.1f} / {statistics.median(p[1] for p in pairs):+.1f}")
        if parts:
            print("  pitch impulse of the stances, planned by the QP / delivered [kg m²/s, medians]: " + "; ".join(parts))
        # Ticks where no QP answered and fallback torques acted: in which runs, and where first
        for name, group in (("completed", [j for j in jumps if j["outcome"] == "completed"]),
                            ("fell", [j for j in jumps if j["outcome"].startswith("fell")])):
            hit = [j for j in group if j.get("fallback_ticks")]
            if group:
                where = ", ".join(f"{j['first_fallback']} ({j['fallback_ticks']})" for j in hit)
                print(f"  QP fallback ticks in {len(hit)} of the {len(group)} {name} runs" + (f"; first in: {where}" if hit else ""))
        # The thrust's touchdown of the runs that tipped over in the jump's flight
        thrusts = [j for j in jumps if "thrust" in j["touchdown"]]
        for name, group in (("completed", [j for j in thrusts if j["outcome"] == "completed"]),
                            ("fell in the jump's flight", [j for j in thrusts if j["outcome"] == "fell in the jump's flight"])):
            if group:
                pitches = [j["touchdown"]["thrust"]["pitch"] for j in group]
                reach = statistics.mean(j["touchdown"]["thrust"]["reach"] for j in group)
                print(f"  {name} ({len(group)}): at the thrust touchdown the torso pitched {statistics.mean(pitches):.0f} deg "
                      f"({min(pitches):.0f}-{max(pitches):.0f}), the foot {reach:.3f} m ahead of the CoM (means)")
    for c in checks:
        what = "run-jump-run" if c["jump"] else "6 s run"
        span = "" if c["span"] is None else f", span {c['span']:.3f} m, cleared {c['cleared']}"
        if c["span"] is not None and c.get("landing_margin") is not None:
            # cleared is false for a run that fell, also after a landing past the pit: say where it landed
            span += f" (landing foot {c['landing_margin']:+.2f} m past the pit)"
        if c.get("reach_floor") is not None:
            span += f", thrust floor lowered to {c['reach_floor']:g} m to reach the board"
        runup = c["runup"]
        if runup is not None and "thrust_index" in runup:
            span += f", thrust after {runup['thrust_index']} running steps off the {runup['leg']} leg"
        speed = "" if c.get("approach_speed") is None else f", approach {c['approach_speed']:.2f} m/s"
        print(f"robustness {c['case']:22s} {what:13s}: {'FELL' if c['fell'] else 'completed'} after {c['steps']} steps"
              f"{span}{speed}, lateral drift {c['drift']:.2f} m")
    if args.json:
        write_json(args.json, {"args": vars(args), "runs": runs, "jumps": jumps, "robustness": checks})
        print(f"wrote {args.json}")
    return 0


def _interval(successes: int, trials: int) -> str:
    lo, hi = wilson_interval(successes, trials)
    return f"95% interval {100 * lo:.0f}-{100 * hi:.0f}%"


#: [kg m²/s] bins of :func:`landing_spin` that the summaries count completions in: below the
#: first, jumps nearly always complete; above the second, nearly none do (docs/humanoid-jump.md,
#: twenty-third session)
LANDING_SPIN_BINS = (10.0, 17.0)


def landing_spin(row: dict[str, Any]) -> float | None:
    """A run-jump-run's margin: the forward pitch momentum (centroidal k_y) [kg m²/s] with
    which the body left the landing stance, or ``None`` if it fell before the landing's liftoff.
    The run-on has to take this spin out; the more of it, the more often the run falls in the
    steps after the landing. Nudging the state at the thrust's apex by 1e-4 m/s moves it by
    about 0.5 kg m²/s (the median sd of a seed's nudged draws) where seeds differ by 4-6 (the sd
    of their means), while the same nudges flip a fifth of the outcomes (docs/humanoid-jump.md,
    twenty-third session)."""
    landing = (row.get("rotation") or {}).get("landing")
    return None if landing is None else float(landing[1])


def spin_bins_line(rows: list[dict[str, Any]]) -> str:
    """Completions counted by :func:`landing_spin` in :data:`LANDING_SPIN_BINS`, as one line."""
    lo, hi = LANDING_SPIN_BINS
    labels = (f"< {lo:g}", f"{lo:g}-{hi:g}", f">= {hi:g}")  # bin i holds LANDING_SPIN_BINS[i-1] <= k_y < [i]
    bins: dict[str, list[bool]] = {label: [] for label in labels}
    for r in rows:
        spin = landing_spin(r)
        if spin is not None:
            bins[labels[bisect.bisect_right(LANDING_SPIN_BINS, spin)]].append(r["outcome"] == "completed")
    return "completed by landing liftoff k_y [kg m²/s]: " + "; ".join(
        f"{key}: {sum(done)} of {len(done)}" for key, done in bins.items())


def _batch_rows(path: str) -> dict[str, list[dict[str, Any]]]:
    """The steady runs ("runs") and the run-jump-runs ("jumps") of a ``--json`` file."""
    import json

    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"--compare {path!r} is not readable as a batch file: {exc}") from None
    out: dict[str, list[dict[str, Any]]] = {}
    for key in ("runs", "jumps"):
        rows = doc.get(key) if isinstance(doc, dict) else None
        if not isinstance(rows, list):
            raise ConfigError(f"--compare {path!r} has no {key!r} list: expected a file written by --json")
        out[key] = rows
    return out


def _outcomes(batch: dict[str, list[dict[str, Any]]]) -> dict[str, dict[int, bool]]:
    """seed -> completed of a batch's steady runs and run-jump-runs."""
    return {key: {int(r["seed"]): (not r["fell"]) if key == "runs" else r["outcome"] == "completed" for r in rows}
            for key, rows in batch.items()}


def margin_line(a: dict[int, float | None], b: dict[int, float | None], names: tuple[str, str] = ("A", "B")) -> str:
    """The paired shift B - A of :func:`landing_spin` (seed -> value) on the seeds where both
    runs left the landing, as one line (or why there is none); ``names`` label A and B."""
    name_a, name_b = names
    try:
        shift = paired_shift(a, b)
    except ConfigError:
        return "landing liftoff k_y: no seed left the landing in both"
    return (f"landing liftoff k_y (the margin; lower is safer), {name_b} - {name_a} on {shift.seeds} seeds that left "
            f"the landing in both: median {shift.median:+.2f} kg m²/s, {name_b} higher in {shift.higher}, lower in "
            f"{shift.lower}, sign test p = {shift.p_value:.3g}")


def compare(path_a: str, path_b: str) -> int:
    """Print the seed-by-seed comparison of two ``--json`` batches (steady runs and jumps)."""
    rows_a, rows_b = _batch_rows(path_a), _batch_rows(path_b)
    batch_a, batch_b = _outcomes(rows_a), _outcomes(rows_b)
    for key, what in (("runs", "steady runs"), ("jumps", "run-jump-runs")):
        a, b = batch_a[key], batch_b[key]
        if not a or not b:
            continue
        c = paired_comparison(a, b)
        print(f"{what} on {c.seeds} common seeds: A {c.both + c.only_a} ({_interval(c.both + c.only_a, c.seeds)}), "
              f"B {c.both + c.only_b} ({_interval(c.both + c.only_b, c.seeds)}); both {c.both}, A only {c.only_a}, "
              f"B only {c.only_b}, neither {c.neither}; exact McNemar p = {c.p_value:.3g}"
              + (f"; seeds in one batch only: {list(c.missing)}" if c.missing else ""))
        if key == "jumps":
            print("  " + margin_line({int(r["seed"]): landing_spin(r) for r in rows_a["jumps"]},
                                     {int(r["seed"]): landing_spin(r) for r in rows_b["jumps"]}))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ConfigError as exc:  # bad input: one line, exit status 2
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
