"""The template plans the humanoid executes: its running gait, its jump plan, and the thrust
and landing re-solved from measured flight apexes during a run-jump-run.

The humanoid's choices are here, each explained where it is defined: a 40 kN/m template (knee
torque), a 3.5 kN jump plan that keeps the CoM above 0.85 m (knee and hip torque), the thrust
re-solved on a take-off board (:func:`thrust_replanner`), the landing re-solved from the
measured jump flight (:func:`landing_replanner`). The simulation that uses them is
:mod:`ljump.sim.jump`.
"""
from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ljump.control.gait_spec import GaitSpec, other
from ljump.control.step_planners import PlanStep
from ljump.errors import ConfigError, LjumpError

_LOG = logging.getLogger(__name__)

HUMANOID_LEG_STIFFNESS = 40e3  # [N/m] template stiffness the humanoid runs on (see running_gait)
#: [m] robot CoM above the template point (see GaitSpec.com_offset) in flat-footed steady
#: running (toe-off: TOE_OFF_COM_OFFSET). With the template point at the hips (7 cm) the
#: robot's leg ran out of reach before the template's liftoff (contact lost at a template leg
#: of ~0.91 m with the knee still bent and saturated) and fell in 3 of 8 six-second runs. At
#: 3 cm the flat-footed stance still ran out of leg: the stance knee's range row capped the
#: push, the liftoffs fell 0.34 m/s short of their reference's vertical speed (median) and 15%
#: of the touchdowns came > 40 ms late. At 0 the shortfall is 0.05 m/s and 0.6% come late; 61
#: of 64 jittered 6-s runs complete against 48 (docs/humanoid-jump.md, eighteenth session).
STEADY_COM_OFFSET = 0.0
#: [m] the same in a run-jump-run's approach and run-on: the thrust, the landing and the board
#: were tuned behind an approach at 3 cm, and at 0 (or 1.5 cm) 6 (5) of 32 jittered jumps
#: complete against 21 (docs/humanoid-jump.md, eighteenth session).
JUMP_COM_OFFSET = 0.03
#: [m] the same in steady running with toe-off: the foot's roll already gives the stance its
#: last push, and with the CoM at the template point as well the toe-off runs fall (7 of 32
#: jittered 6-s runs complete, against 29 at 3 cm; eighteenth session).
TOE_OFF_COM_OFFSET = 0.03


def steady_com_offset(toe_off: bool = False) -> float:
    """The steady gait's CoM above the template point [m]: :data:`STEADY_COM_OFFSET` on flat
    feet, :data:`TOE_OFF_COM_OFFSET` with the feet rolling onto their toes."""
    return TOE_OFF_COM_OFFSET if toe_off else STEADY_COM_OFFSET


#: [m] the CoM offsets a gait may take: the robot's CoM lies ~7 cm above its hips, and a
#: template point more than 10 cm from the CoM either way leaves the leg out of reach.
MAX_COM_OFFSET = 0.1


def check_com_offset(com_offset: float) -> float:
    """``com_offset`` [m] if it is a number within ±:data:`MAX_COM_OFFSET`, else a ConfigError."""
    if not (isinstance(com_offset, (int, float)) and math.isfinite(com_offset) and abs(com_offset) <= MAX_COM_OFFSET):
        raise ConfigError(f"com_offset={com_offset!r} is not allowed: expected a number of metres within "
                          f"±{MAX_COM_OFFSET}")
    return float(com_offset)


def running_gait(
    speed: float,
    config: Any = None,
    *,
    leg_stiffness: float | None = HUMANOID_LEG_STIFFNESS,
    com_offset: float | None = None,
    toe_off: bool = False,
) -> GaitSpec:
    """The gait the humanoid runs at ``speed`` [m/s]: a periodic 3D-SLIP gait and its dead-beat
    foot-placement gain (:func:`ljump.gait.feedback.foot_placement_gain`).

    ``leg_stiffness`` [N/m] replaces ``config.gait.k_s`` (``None``: keep it). The humanoid's
    knees (700 N m) cannot compress a 20 kN/m template leg at 6 m/s: its ~3.5 kN peak with
    ~17 cm of compression needs a knee bent ~90 deg and ~1000 N m. A 40 kN/m template has the
    same peak force with ~9 cm of compression, which the knee can hold. ``com_offset``: the
    robot's CoM above the template point [m] (default: :func:`steady_com_offset` of
    ``toe_off``, the feet rolling onto their toes or flat; a jump's approach runs at
    :data:`JUMP_COM_OFFSET`).
    """
    from dataclasses import replace as dc_replace

    from ljump.config import load_config
    from ljump.gait.feedback import foot_placement_gain
    from ljump.gait.running import solve_gait

    offset = check_com_offset(steady_com_offset(toe_off) if com_offset is None else com_offset)
    cfg = load_config() if config is None else config
    settings = cfg.gait if leg_stiffness is None else dc_replace(cfg.gait, k_s=float(leg_stiffness))
    gait = solve_gait(speed, settings, cfg.model)
    gain = foot_placement_gain(gait, settings, cfg.model)
    return GaitSpec.from_gait(gait, gain, cfg.model.m, cfg.model.g, com_offset=offset)


HUMANOID_JUMP_SETTINGS: dict[str, Any] = {
    "gait.k_s": HUMANOID_LEG_STIFFNESS,
    # 4 kN (the paper's) saturates the knees and hips through the last third of the thrust; the
    # robot then leaves with 5-40 kg m²/s of forward pitch momentum and 3 of 8 jittered jumps
    # tipped over in flight. At 3.5 kN the thrust is tracked (span within ~5% of the re-solved
    # plan) and 10 of 24 run-jump-runs over the pit completed, against 2 of 8 at 4 kN.
    "thrust.max_vertical_grf": 3500.0,
    "landing.max_vertical_grf": 3500.0,
    "thrust.min_com_height": 0.85,
    "landing.min_com_height": 0.85,
    "landing.max_liftoff_leg_length": 1.0,
    "landing.return_mode": "least_squares",
}


def humanoid_config(config: Any = None) -> Any:
    """``config`` (default: the default config) with :data:`HUMANOID_JUMP_SETTINGS` on top,
    except for the keys the user set: those ``config`` changes from the default config (a YAML
    file's) and those set explicitly at any value (``--set``, ``load_config``'s overrides,
    ``update_config``; :func:`ljump.config.explicit_keys`). So ``--set
    landing.max_vertical_grf=4000``, the default config's value, runs the humanoid at 4 kN; it
    used to be taken as untouched and ran at the humanoid's 3.5 kN."""
    from ljump.api import config_value, update_config
    from ljump.config import explicit_keys, load_config

    default = load_config()
    given = default if config is None else config
    chosen = explicit_keys(given)
    untouched = {key: value for key, value in HUMANOID_JUMP_SETTINGS.items()
                 if key not in chosen and config_value(given, key) == config_value(default, key)}
    return update_config(given, untouched)


BOARD_MAX_ITER = 80  # IPOPT iterations of the re-solve with the take-off board (see thrust_replanner)
#: [m] where the re-solved thrust foot may land, relative to the calibrated board. Up to 10 cm
#: late (the foot centre stays >= 5 cm before the pit, GAP_MARGIN) and 20 cm early. A board of
#: +-5 cm cost some re-solves up to 1 m of span (1.33 m plans in 2 of 16 jittered runs, both of
#: which tipped over in the flight).
BOARD_WINDOW = (-0.2, 0.1)
#: An on-board re-solve shorter than this fraction of the nominal span is checked against the
#: re-solve without the board (see :func:`prefer_free_plan`). One run of the done-when command
#: got a 1.143 m plan on the board (nominal 2.2 m), took off at vz 1.0 m/s and fell into the pit;
#: on-board plans inside the window are 2.19-2.21 m, a board 29 cm early gives 1.89 m (86%).
SHORT_PLAN_FRACTION = 0.8
#: [m] template CoM floors (``thrust.min_com_height``) a thrust re-solve lowers its stance to, in
#: turn, when a late run-up's board is beyond the free plan's reach at the humanoid plan's 0.85 m
#: (:data:`HUMANOID_JUMP_SETTINGS`). The free optimum sits on that floor: from the held-slow
#: robustness apex (1.05 m, 5.68 m/s) its thrust foot lands 1.30, 1.38, 1.46, 1.53, 1.58 and
#: 1.63 m past the apex at floors of 0.85-0.75 m (2 cm steps), and the span grows 2.21 -> 2.69 m,
#: while no plan at 0.85 m puts the foot further (docs/humanoid-jump.md, twenty-sixth and
#: twenty-seventh sessions). The lowest is 0.76 m: the robot's CoM 0.70 m (PLAN_OFFSET below it),
#: against the paper's 0.72 m template floor and the 700 N m knees.
REACH_FLOORS = (0.82, 0.79, 0.76)


@dataclass(frozen=True, eq=False)
class JumpSetup:
    """What a run-jump-run needs: the optimized jump, its plan, the running gait, the span."""

    result: Any  # ljump.jump.pipeline.JumpResult
    plan: Any  # ljump.jump.plan.JumpPlan
    gait: GaitSpec
    template_span: float


def jump_plan(
    speed: float, config: Any = None, plan_path: str | Path | None = None, *, com_offset: float | None = None,
) -> JumpSetup:
    """The thrust/landing plan and the running gait of a run-jump-run at ``speed`` (the robot's
    CoM ``com_offset`` [m] above the template point in its running stances; default
    :data:`JUMP_COM_OFFSET`).

    With ``plan_path`` (a ``result.json`` of ``ljump optimize``) the plan is re-optimized from
    that file's speed and config (deterministic, a few seconds). Otherwise ``config`` (default:
    the default config) with :data:`HUMANOID_JUMP_SETTINGS` on top, where the config leaves a
    key at its default (:func:`humanoid_config`): the paper's thrust (CoM down to 0.72 m, 4 kN through a
    deeply bent leg) needs ~1000 N m at the humanoid's 700 N m knees, so the humanoid's plan keeps
    the CoM above 0.85 m, runs on the 40 kN/m template and lands with a reachable leg (no exact
    return to the gait; the running feedback recovers).
    """
    import json

    from ljump.config import config_from_dict
    from ljump.jump.pipeline import optimize_jump
    from ljump.jump.plan import build_plan

    if plan_path is not None:
        doc = json.loads(Path(plan_path).read_text())
        if "config" not in doc or "speed" not in doc:
            raise ConfigError(f"plan={str(plan_path)!r} is not a result.json of 'ljump optimize' (no speed/config)")
        cfg = config_from_dict(doc["config"])
        speed = float(doc["speed"])
    else:
        cfg = humanoid_config(config)
    result = optimize_jump(speed, cfg)
    plan = build_plan(result, steps_before=2, steps_after=0)
    # The approach always runs on the humanoid's template stiffness (see running_gait), also
    # for a --plan optimized with another gait: thrust and landing come from the plan.
    gait = running_gait(speed, cfg, com_offset=JUMP_COM_OFFSET if com_offset is None else com_offset)
    return JumpSetup(result, plan, gait, float(result.span["total"]))


def apex_gait(setup: JumpSetup, apex: np.ndarray, velocity: np.ndarray) -> Any:
    """The plan's gait with its TOF replaced by a measured apex: ``apex`` [m] (template point,
    world; its x is dropped, the plan's TOF is at x = 0) and ``velocity`` [m/s] (its vertical
    part is dropped: an apex). What a thrust re-solve (:func:`thrust_replanner`) starts from."""
    from dataclasses import replace as dc_replace

    return dc_replace(
        setup.result.gait,
        tof_position=(0.0, float(apex[1]), float(apex[2])),
        tof_velocity=(float(velocity[0]), float(velocity[1]), 0.0),
    )


def thrust_replanner(
    setup: JumpSetup, config: Any = None, board_x: float | None = None,
    board_window: tuple[float, float] | None = None, thrust_hooks: tuple[Callable[[Any], None], ...] = (),
) -> Callable[[np.ndarray, np.ndarray], Any]:
    """A :attr:`JumpPlanner.replan` callback: thrust and landing re-optimized (warm-started from
    the nominal result) from a measured apex, i.e. the gait's TOF replaced by it. The solve runs
    while the simulation waits (a few seconds of wall time: far from a real-time controller);
    a failed solve keeps the nominal plan. The callback records its last result and timing.

    ``board_x`` [m, world]: the re-solved thrust puts its foot on the take-off board, i.e.
    within ``board_x + board_window`` (default :data:`BOARD_WINDOW`; the config's
    ``thrust.terms.board`` term), so a run-up that arrives late still takes off in front of the
    pit. An on-board plan shorter than :data:`SHORT_PLAN_FRACTION` of the nominal span is
    re-solved without the board, and that plan is taken if its foot is not late
    (:func:`prefer_free_plan`; ``state['short_board_span']`` keeps the span set aside). A board
    out of reach of a late run-up (the free plan's foot lands before the window) is reached by a
    deeper thrust: the free plan at the highest of :data:`REACH_FLOORS` whose foot lands on the
    board, re-solved on it if the foot lands past it (``state['reach_floor']``).

    ``thrust_hooks``: pipeline hooks (``problem -> None``, as ``optimize_jump(thrust_hooks=...)``
    takes them) added to every thrust solve of the re-solve: a caller's own terms, e.g. a
    constraint from the robot's measured state (docs/screens/replan_screens.py)."""
    from ljump.api import update_config
    from ljump.jump.pipeline import optimize_jump
    from ljump.jump.plan import build_plan

    cfg = setup.result.config if config is None else humanoid_config(config)
    state: dict[str, Any] = {}

    def replan(apex: np.ndarray, velocity: np.ndarray) -> tuple[PlanStep, PlanStep] | None:
        t0 = time.perf_counter()
        gait = apex_gait(setup, apex, velocity)
        errors: list[str] = []

        def solve(step_cfg: Any) -> tuple[Any, Any] | None:
            """(result, plan), or None with the error recorded: a plan that cannot be built
            (e.g. its landing's flight never reaches the gait's touchdown) counts as a failure."""
            try:
                res = optimize_jump(setup.result.speed, step_cfg, gait=gait, warm_start=setup.result,
                                   thrust_hooks=tuple(thrust_hooks))
                return res, build_plan(res, steps_before=0, steps_after=0)
            except LjumpError as exc:
                errors.append(str(exc))
                return None

        def span(solved: tuple[Any, Any]) -> float:
            return float(solved[0].span["total"])

        def foot_x(solved: tuple[Any, Any]) -> float:
            return float(solved[0].thrust_sim.foot_position[0] + apex[0])  # [m, world]

        def reach_board(free: tuple[Any, Any], earliest: float, latest: float) -> tuple[float, tuple[Any, Any]] | None:
            """(floor, plan) of the highest :data:`REACH_FLOORS` floor whose free plan puts the
            foot on or past the board window's start ``earliest`` [m, world], its foot pulled
            back onto the board if it lands past ``latest``; None if the foot is not late, or
            no floor reaches. Free solves converge where a board out of reach runs IPOPT to
            BOARD_MAX_ITER, so the floors are tried without the board."""
            if foot_x(free) >= earliest:
                return None
            for floor in (f for f in REACH_FLOORS if f < cfg.thrust.min_com_height):
                lowered = update_config(cfg, {"thrust.min_com_height": floor})
                deeper = solve(lowered)
                if deeper is None or foot_x(deeper) < earliest:
                    continue
                if foot_x(deeper) > latest:
                    deeper = solve(update_config(lowered, board_terms))
                return None if deeper is None else (floor, deeper)
            return None

        chosen, short_board_span = None, None
        lo, hi = BOARD_WINDOW if board_window is None else board_window
        board_terms = {} if board_x is None else {
            "thrust.terms.board.x": float(board_x + 0.5 * (lo + hi) - apex[0]),
            "thrust.terms.board.half_width": 0.5 * (hi - lo), "solver.max_iter": BOARD_MAX_ITER}
        if board_x is not None:  # the plan's TOF is at x = 0: the board relative to the apex
            # A board out of reach ran IPOPT to its 500 iterations (24 s); a feasible one
            # converges in < 60, so the board attempt gets BOARD_MAX_ITER.
            chosen = solve(update_config(cfg, board_terms))
        on_board = chosen is not None
        reach_floor = None
        if chosen is None or span(chosen) < SHORT_PLAN_FRACTION * setup.template_span:
            free = solve(cfg)  # without the board: the board is out of reach, or its plan is short
            if chosen is None and free is not None and board_x is not None:
                reached = reach_board(free, float(board_x) + lo, float(board_x) + hi)
                if reached is not None:
                    reach_floor, chosen, on_board = reached[0], reached[1], True
            if chosen is None:
                chosen = free
            elif free is not None and reach_floor is None and prefer_free_plan(
                    span(chosen), span(free), foot_x(free), float(board_x) + hi):  # a short plan on the board
                short_board_span, chosen, on_board = span(chosen), free, False
        if chosen is None:
            _LOG.warning("thrust re-solve failed (%s); keeping the nominal plan", errors)
            state.update(ok=False, error="; ".join(errors), wall_time=time.perf_counter() - t0)
            return None
        plan = chosen[1]
        state.update(
            ok=True, span=span(chosen), wall_time=time.perf_counter() - t0,
            on_board=on_board,
            error="; ".join(errors) or None,
            board_x=board_x,  # with the apex in the replan record: enough to repeat the re-solve
            short_board_span=short_board_span,  # [m] an on-board plan set aside for the free one
            reach_floor=reach_floor,  # [m] the lowered thrust floor that reached the board, or None
        )
        return PlanStep.from_plan(plan, "thrust"), PlanStep.from_plan(plan, "landing")

    replan.state = state  # type: ignore[attr-defined]
    return replan


def prefer_free_plan(board_span: float, free_span: float, free_foot_x: float, latest_foot_x: float) -> bool:
    """Whether the re-solve without the take-off board replaces a short one on it.

    ``board_span``, ``free_span``: the two plans' spans [m]; ``free_foot_x``: where the free
    plan's thrust foot lands [m, world]; ``latest_foot_x``: the latest safe foot position (the
    board window's end, :data:`GAP_MARGIN` minus 5 cm before the pit) [m, world].

    The board is there to keep a late run-up out of the pit, not to shorten the jump: when the
    free plan's foot is not late, its longer span is taken.
    """
    return free_foot_x <= latest_foot_x and free_span > board_span


def landing_replanner(
    setup: JumpSetup, config: Any = None, target_gait: Callable[[np.ndarray], Any] | None = None,
) -> Callable[[np.ndarray, np.ndarray], PlanStep | None]:
    """A :attr:`JumpPlanner.replan_landing` callback: the landing NLP re-solved (warm-started
    from the nominal landing) from the apex of the measured jump flight [template point, m and
    m/s], re-simulated with the adaptive integrator; a failed solve keeps the previous landing.

    The humanoid's thrust brakes less than its plan (it leaves ~1 m/s faster), so the plan's
    landing, made for the planned flight, met the robot 1 m/s too fast: it braked hard late in
    the stance and the body pitched forward over the next step.

    ``target_gait``: the gait (a :class:`ljump.gait.running.Gait`) whose TOF the landing returns
    to, as a function of the flight apex's velocity [m/s]; default the plan's gait. (A gait at
    the flight's own speed completed main's counts: docs/screens/replan_screens.py.)
    """
    from ljump.jump.pipeline import make_transcription, solve_landing

    cfg = setup.result.config if config is None else humanoid_config(config)
    gait = setup.result.gait
    leg = other(setup.gait.leg)
    # the nominal plan was built with this config, so its transcription is known to be valid
    transcription = make_transcription(cfg.transcription, setup.result.transcription)
    state: dict[str, Any] = {}

    def replan(apex: np.ndarray, velocity: np.ndarray) -> PlanStep | None:
        t0 = time.perf_counter()
        errors: list[str] = []
        target = gait if target_gait is None else target_gait(velocity)
        # Warm-started first; then from the NLP's own guess. A low flight can leave the nominal
        # landing's touchdown out of reach: IPOPT then stops at iteration 0 with
        # Invalid_Number_Detected (21 of 656 landing re-solves in the issue-8 batches).
        for warm_start in (setup.result, None):
            try:
                sol, sim, _ = solve_landing(apex, velocity, target, cfg, transcription, warm_start=warm_start)
                break
            except LjumpError as exc:
                errors.append(str(exc))
        else:
            _LOG.warning("landing re-solve failed (%s); keeping the landing of the plan", errors)
            state.update(ok=False, error="; ".join(errors), wall_time=time.perf_counter() - t0)
            return None
        state.update(ok=True, error="; ".join(errors) or None, wall_time=time.perf_counter() - t0,
                     warm_started=not errors, parameters=sol.parameters.as_array().tolist())
        return PlanStep.from_step(sim, "landing", leg, cfg.model.m, cfg.model.g)

    replan.state = state  # type: ignore[attr-defined]
    return replan
