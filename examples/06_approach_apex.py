"""Example 6: how high the approach's last flight peaks, and what that costs the humanoid's jump.

In a run-jump-run (``ljump simulate --gap``) the thrust and landing are re-solved at the apex
before the thrust, from the measured state (``ljump.sim.plans.thrust_replanner``): the plan's
TOF is replaced by that apex. The humanoid's plan keeps its CoM above 0.85 m in stance and its
vertical force below 3.5 kN (``HUMANOID_JUMP_SETTINGS``), so a flight that peaks higher brings
more downward speed into a stance that may neither sink further nor push harder: the plan puts
its foot less far ahead and jumps shorter. This script re-solves the humanoid's thrust from
apexes of several heights at the gait's speed and prints, per height:

- the span without a board, the touchdown angle, the downward speed at touchdown, how far past
  the apex the thrust foot lands (``foot``), and the
  sensitivities (d span estimate / d bound) of the stance's CoM-height floor and liftoff leg
  length, the two bounds the plan leans on;
- the span with the foot on a take-off board ``--leads`` metres ahead of the apex, as the
  simulation's run-up asks (an on-board plan shorter than 80% of the nominal is re-solved
  without the board; that one is shown as ``free``; a board beyond the free plan's reach is
  reached by a deeper thrust, shown with the lowered CoM floor, e.g. ``2.641 @0.76``).

``--floors`` adds a table of the free re-solve from each apex at other CoM floors
(``thrust.min_com_height``): how far past the apex the foot lands and the span, the reach a
deeper thrust buys (``ljump.sim.plans.REACH_FLOORS``).

Heights are the template point's; the robot's CoM is ``PLAN_OFFSET`` (-0.06 m) below it in the
jump, so a robot whose running flights peak at the running gait's apex target brings its thrust
a template apex ``com_offset - PLAN_OFFSET`` (9 cm) above the gait's TOF (the last line).

Run:  python examples/06_approach_apex.py [--fast] [--heights 0.98,1.02,1.07] [--leads 1.2,1.5] [--apex-speed V]
      [--floors 0.85,0.81,0.77]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread, as in the simulation's re-solves

import numpy as np  # noqa: E402

import ljump  # noqa: E402

FAST = {"transcription.intervals": 14, "transcription.graded_intervals": 6}
HEIGHTS = (0.96, 0.98, 1.00, 1.02, 1.04, 1.07)  # [m] template point
HEIGHTS_FAST = (0.98, 1.07)
LEADS = (1.2, 1.5)  # [m] board ahead of the apex: the jittered batches' 1.0-1.8 m, their middle


def _floats(text: str, name: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ljump.ConfigError(f"{name}={text!r} is not allowed: expected comma-separated numbers [m]") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise ljump.ConfigError(f"{name}={text!r} is not allowed: expected positive numbers [m]")
    return values


def free_resolve(setup: Any, height: float, speed: float, floor: float | None = None) -> Any:
    """The thrust and landing re-solved from an apex ``height`` [m] high at ``speed`` [m/s],
    as the simulation's re-solve without a board does (a :class:`~ljump.jump.pipeline.JumpResult`),
    with the thrust's CoM floor at ``floor`` [m] (default: the plan's).
    Like that re-solve, a result whose plan cannot be built (e.g. a landing flight that never
    comes down to the gait's touchdown height) is a failure (:class:`ljump.LjumpError`)."""
    from ljump.jump.pipeline import optimize_jump
    from ljump.jump.plan import build_plan
    from ljump.sim.plans import apex_gait

    gait = apex_gait(setup, np.array([0.0, 0.0, height]), np.array([speed, 0.0, 0.0]))
    config = setup.result.config if floor is None else ljump.update_config(
        setup.result.config, {"thrust.min_com_height": floor})
    result = optimize_jump(setup.result.speed, config, gait=gait, warm_start=setup.result)
    build_plan(result, steps_before=0, steps_after=0)
    return result


def board_resolve(setup: Any, height: float, speed: float, lead: float) -> str:
    """The simulation's re-solve with the board ``lead`` [m] ahead of the apex: its span [m]."""
    from ljump.sim.plans import thrust_replanner

    replan = thrust_replanner(setup, board_x=lead)
    replan(np.array([0.0, 0.0, height]), np.array([speed, 0.0, 0.0]))
    state = replan.state  # type: ignore[attr-defined]
    if not state.get("ok"):
        return f"{'failed':>13s}"
    how = " free" if not state["on_board"] else ("" if state.get("reach_floor") is None else f" @{state['reach_floor']:g}")
    return f"{state['span']:.3f}{how}".rjust(13)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="coarse mesh, two heights, one lead")
    parser.add_argument("--speed", type=float, default=6.0, help="running speed [m/s]")
    parser.add_argument("--heights", default=None, help="apex heights, template point [m] (comma-separated)")
    parser.add_argument("--leads", default=None, help="board ahead of the apex [m] (comma-separated)")
    parser.add_argument("--apex-speed", type=float, default=None, metavar="V",
                        help="forward speed at the apex [m/s] (default: the plan's TOF speed), e.g. a robustness "
                             "run's sim.json replan.apex velocity")
    parser.add_argument("--floors", default=None,
                        help="also re-solve each apex without a board at these thrust CoM floors [m] (comma-separated)")
    args = parser.parse_args(argv)
    heights = _floats(args.heights, "--heights") if args.heights else (HEIGHTS_FAST if args.fast else HEIGHTS)
    leads = _floats(args.leads, "--leads") if args.leads else (LEADS[-1:] if args.fast else LEADS)
    if args.apex_speed is not None and not (math.isfinite(args.apex_speed) and args.apex_speed > 0.0):
        raise ljump.ConfigError(f"--apex-speed={args.apex_speed!r} is not allowed: expected a speed > 0 m/s")
    floors = _floats(args.floors, "--floors") if args.floors else ()

    from ljump.sim.jump import PLAN_OFFSET
    from ljump.sim.plans import jump_plan

    setup = jump_plan(args.speed, ljump.update_config(ljump.load_config(), FAST) if args.fast else None)
    speed = float(setup.result.gait.tof_velocity[0]) if args.apex_speed is None else args.apex_speed
    nominal_height = float(setup.result.gait.tof_position[2])
    print(f"humanoid plan at {args.speed:g} m/s: nominal span {setup.template_span:.3f} m from its TOF "
          f"{nominal_height:.3f} m high (template point); apexes at {speed:.3f} m/s")
    header = (f"{'apex [m]':>8s} {'CoM [m]':>8s} {'span [m]':>9s} {'flight':>7s} {'theta':>6s} {'vz_td':>6s} {'foot':>6s} "
              f"{'dS/d min_com_height':>20s} {'dS/d liftoff_leg':>17s}"
              + "".join(f"{f'board {lead:g} m':>13s}" for lead in leads))
    print(header)
    spans: list[tuple[float, float]] = []
    for height in heights:
        try:
            res = free_resolve(setup, height, speed)
        except ljump.LjumpError as exc:  # a failed solve is a row of its own; the table goes on
            print(f"{height:8.3f} {height + PLAN_OFFSET:8.3f}  failed: {exc}")
            continue
        terms = res.thrust.terms
        spans.append((height, float(res.span["total"])))
        print(f"{height:8.3f} {height + PLAN_OFFSET:8.3f} {res.span['total']:9.3f} {res.span['flight']:7.3f} "
              f"{math.degrees(res.thrust.parameters.theta):6.1f} {res.thrust_sim.touchdown_velocity[2]:6.2f} {res.thrust_sim.foot_position[0]:6.3f} "
              f"{terms['min_com_height'].sensitivity:20.2f} {terms['liftoff_leg_length'].sensitivity:17.2f}"
              + "".join(board_resolve(setup, height, speed, lead) for lead in leads))
    if len(spans) >= 2:
        z, s = np.array(spans).T
        slope = float(np.polyfit(z, s, 1)[0])
        print(f"span against apex height: {slope:+.2f} m/m (least squares over {len(spans)} heights)")
    if floors:
        print(f"{'apex [m]':>8s} {'floor [m]':>9s} {'span [m]':>9s} {'foot [m]':>9s} {'theta':>6s} {'vz_lo':>6s}")
    for height, floor in ((h, f) for h in heights for f in floors):
        try:
            res = free_resolve(setup, height, speed, floor)
        except ljump.LjumpError as exc:
            print(f"{height:8.3f} {floor:9.3f}  failed: {exc}")
            continue
        print(f"{height:8.3f} {floor:9.3f} {res.span['total']:9.3f} {res.thrust_sim.foot_position[0]:9.3f} "
              f"{math.degrees(res.thrust.parameters.theta):6.1f} {res.thrust_sim.liftoff_velocity[2]:6.2f}")
    gait = setup.gait  # the approach's gait: the robot's CoM JUMP_COM_OFFSET above the template point
    robot_apex = gait.tof_height + gait.com_offset
    print(f"a robot whose flights peak at the running gait's target (CoM {robot_apex:.3f} m) enters the thrust "
          f"from a template apex of {robot_apex - PLAN_OFFSET:.3f} m ({robot_apex - PLAN_OFFSET - nominal_height:+.3f} m "
          f"against the plan's TOF)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ljump.LjumpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
