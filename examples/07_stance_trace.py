"""Example 7: where one stance's pitch comes from, window by window.

Runs one run-jump-run over the pit (as examples/05: seed ``--seed``'s jittered release, or the
done-when command's own release without ``--seed``) and prints one stance of it
(``--stance thrust``, ``landing`` or ``run``, the ``--index``-th of that label) in windows of
``--window`` ms: where the CoM is over the stance foot, the ground force, the pitch moment
about the CoM the QP planned and the one the body got, the centre of pressure that moment
implies (ahead of the sole's centre; the sole reaches 0.11 m either way), the torso's pitch
and the pitch momentum (:mod:`ljump.sim.stance_wrench`).

The seventeenth session's comparison (docs/humanoid-jump.md): seed 4's thrust behind the
flat-footed approach, which leaves the ground with the body's pitch momentum unchanged, and
behind a toe-off approach, which leaves it spinning forward:

      python examples/07_stance_trace.py --seed 4 --stance thrust
      python examples/07_stance_trace.py --seed 4 --stance thrust --toe-off --toe-off-stances run,landing

The last line splits the stance's CoM velocity change into the foot plant (its first 12 ms,
where the template stops its stance-leg mass) and the rest, in the reference the controller
tracked and in the robot (twenty-first session; ``--approach-speed-error V`` runs the jittered
release V m/s off the gait's speed and held there, as examples/05's):

      python examples/07_stance_trace.py --stance landing

``--set KEY=VALUE`` changes the jump plan's config as examples/05's ``--set`` does, e.g. the
thirty-eighth session's held-fast landing with the robot's own stance-leg mass (``--seed 0
--approach-speed-error 0.3 --stance landing --set model.m2=4 --set model.m1=68.6``). A stance
the run fell in has no record to trace; docs/screens/landing_at_edge.py reads a fallen
landing's ticks instead.
It takes examples/05's robot flags (``--toe-off``, ``--approach-lean``, ``--board-shift``,
``--stride-trim`` and the rest: ``python examples/07_stance_trace.py --help``), so a seed of any of
those batches runs as it did there, e.g. the toe-off approach of the seventeenth to thirty-fourth
sessions:

      python examples/07_stance_trace.py --seed 5 --approach-speed-error -0.3 --stance thrust \
          --toe-off --toe-off-stances run,landing --toe-off-ramp 4 --approach-lean 0.3 --board-shift 0.25

``--flight``
also prints the jump's flight every 20 ms from the thrust's liftoff to the landing's touchdown
(or the fall): where the CoM is against the pit, its height, the pelvis height (the fall test
is the pelvis too low or the torso tilted past 60 deg), the torso's pitch and tilt, and the
pitch momentum; and before it the pit, how far before it the thrust foot came down, and the
re-solved plan. Seed 22 of the thirty-fifth session's held-slow batch falls into the pit:

      python examples/07_stance_trace.py --seed 22 --approach-speed-error -0.3 --flight --toe-off \
          --toe-off-stances run,landing --toe-off-ramp 4 --approach-lean 0.3 --board-shift 0.25 \
          --stride-trim 0.1 --stride-trim-raise-cap 0

Run:  python examples/07_stance_trace.py [--seed N [--approach-speed-error V]] [--stance thrust|landing|run]
      [--index K] [--window MS] [--flight] [--flat] [--fast] [examples/05's robot flags]
"""

from __future__ import annotations

import argparse
import importlib.util
import logging
import math
import os
import sys
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

for _threads in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")  # as examples/05: a seed repeats bit for bit

from ljump.control.running import STANCE_LABELS as LABELS  # noqa: E402
from ljump.errors import ConfigError, LjumpError  # noqa: E402

if TYPE_CHECKING:
    from ljump.sim.run_record import RunResult



def _load_batches() -> ModuleType:
    """examples/05, whose robot flags and :class:`Robot` this trace takes."""
    path = Path(__file__).with_name("05_simulation_batches.py")
    spec = importlib.util.spec_from_file_location("simulation_batches", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def parse(argv: list[str], batches: ModuleType) -> tuple[argparse.Namespace, Any]:
    """The parsed flags and examples/05's ``Robot`` of them; a ConfigError for a bad one."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=None, help="examples/05's jittered release of this seed (default: the gait's own)")
    ap.add_argument("--stance", default="thrust", help="the stance's label: run, thrust or landing")
    ap.add_argument("--index", type=int, default=0, help="which stance of that label (0: the first)")
    ap.add_argument("--window", type=float, default=10.0, help="window [ms]")
    ap.add_argument("--flight", action="store_true",
                    help="also print the jump's flight every 20 ms: the CoM against the pit, the pelvis, the torso")
    ap.add_argument("--flat", action="store_true", help="a flat runway instead of the pit")
    ap.add_argument("--fast", action="store_true",
                    help="a flat runway, 2 running stances before the thrust and 1 after (for the tests)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override for the jump plan, as examples/05's --set (repeatable), e.g. model.m2=4")
    batches.add_robot_flags(ap)
    args = ap.parse_args(argv)
    batches._plan_config(tuple(args.set))  # a bad key or value stops here, before any simulation
    if args.stance not in LABELS:
        raise ConfigError(f"--stance={args.stance!r} is not allowed: expected one of {', '.join(LABELS)}")
    if args.index < 0:
        raise ConfigError(f"--index={args.index!r} is not allowed: expected a whole number >= 0")
    if not (args.window > 0 and math.isfinite(args.window)):
        raise ConfigError(f"--window={args.window!r} is not allowed: expected a number > 0 ms")
    if args.approach_speed_error != 0.0 and args.seed is None:
        raise ConfigError(f"--approach-speed-error={args.approach_speed_error!r} is not allowed without --seed")
    return args, batches.robot_from_args(args, jump_only=True)


def print_flight(result: RunResult, doc: dict[str, Any], every: float = 0.02) -> None:
    """The jump's flight every ``every`` s, thrust liftoff to landing touchdown or the fall."""
    import numpy as np

    thrust = next((s for s in result.steps if s.label == "thrust"), None)
    if thrust is None or thrust.liftoff_time is None:
        print("no jump flight: the run did not lift off from a thrust")
        return
    landing = next((s for s in result.steps if s.label == "landing"), None)
    sim = result.sim
    end = landing.touchdown_time if landing is not None else (sim.fall_time if sim.fell else sim.t[-1])
    gap = doc.get("gap")
    if gap:
        print(f"pit {gap['start']:.3f}-{gap['end']:.3f} m (x, world); the thrust foot came down "
              f"{doc['takeoff_margin']:.2f} m before it; re-solved plan {doc['template_span']:.3f} m")
    else:
        print("no pit (a flat runway)")
    edge, name = (gap["end"], "past the pit") if gap else (thrust.foot[0], "past the thrust foot")
    stride = max(int(round(every / float(np.median(np.diff(sim.t))))), 1)  # ticks per row
    print(f"   t [s]   CoM x {name} [m]   CoM z [m]   pelvis z [m]   torso pitch / tilt [deg]   k_y [kg m²/s]")
    for i in np.flatnonzero((sim.t >= thrust.liftoff_time) & (sim.t <= end))[::stride]:
        print(f"   {sim.t[i]:.3f}   {sim.com[i][0] - edge:+18.3f}   {sim.com[i][2]:9.3f}   {sim.pelvis_height[i]:12.3f}"
              f"   {math.degrees(result.torso_pitch[i]):+11.1f} / {math.degrees(sim.torso_tilt[i]):4.1f}"
              f"   {result.angular_momentum[i][1]:+13.1f}")
    print(f"   the flight ends at {end:.3f} s: " + ("the landing's touchdown" if landing is not None
                                                    else "the fall" if sim.fell else "the run's end"))


def main(argv: list[str] | None = None) -> int:
    try:
        batches = _load_batches()
        args, robot = parse(sys.argv[1:] if argv is None else argv, batches)  # checked before the plan's ~12 s solve
        logging.disable(logging.WARNING)
        from ljump.sim.jump import simulate_jump
        from ljump.sim.plans import jump_plan
        from ljump.sim.robustness import jittered_release
        from ljump.sim.stance_wrench import FOOT_PLANT_TIME, MIN_COP_FORCE, foot_plant, stance_wrench

        setup = jump_plan(batches.SPEED, batches._plan_config(tuple(args.set)), com_offset=robot.jump_com_offset)
        release = (None if args.seed is None
                   else jittered_release(setup.gait, args.seed, batches.JITTER, robot.approach_speed_error))
        gap = None if args.flat or args.fast else setup.template_span - batches.GAP_BELOW_SPAN
        short = {"steps_before": 2, "steps_after": 1} if args.fast else {"steps_before": robot.steps_before}
        result, doc = simulate_jump(batches.SPEED, gap=gap, setup=setup, release_velocity=release, toe_off=robot.toe_off,
                                    model_file=robot.model, settings=robot.settings(), board_shift=robot.board_shift,
                                    board_with_speed_error=robot.board_with_speed_error,
                                    runup_early=robot.runup_early, **short)
    except LjumpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    chosen = [s for s in result.steps if s.label == args.stance]
    outcome = "completed" if not result.sim.fell else f"fell at t = {result.sim.fall_time:.3f} s"
    print(f"run-jump-run ({'seed ' + str(args.seed) if args.seed is not None else 'the gait release'}"
          f"{', toe-off' if args.toe_off else ''}): {outcome}; span {doc['measured_span']} m, plan {doc['template_span']:.3f} m")
    if args.flight:
        print_flight(result, doc)
    if len(chosen) <= args.index:
        print(f"no {args.stance} stance number {args.index} (the run has {len(chosen)})")
        return 1
    step = chosen[args.index]
    trace = stance_wrench(result, step)
    planned, delivered = trace.impulses()
    print(f"{step.label} stance ({step.leg} foot), touchdown at {step.touchdown_time:.3f} s, "
          f"{1e3 * (step.liftoff_time - step.touchdown_time):.0f} ms; pitch impulse planned {planned:+.1f}, "
          f"delivered {delivered:+.1f} kg m²/s (positive pitches the body forward)")
    print("   t [ms]  CoM-foot x, z [m]   force x, z [N]   moment planned / got [N m]   CoP ahead [m]   torso [deg]   k_y [kg m²/s]")
    for row in trace.windows(args.window / 1e3):
        # no centre of pressure under a small vertical force (MIN_COP_FORCE): say so, not "+nan"
        cop = f"{row['cop_ahead']:+.3f}" if math.isfinite(row["cop_ahead"]) else f"<{MIN_COP_FORCE:.0f} N"
        print(f"   {1e3 * row['time']:6.0f}  {row['com_x']:+.3f} {row['com_z']:.3f}     {row['force_x']:+6.0f} {row['force_z']:5.0f}"
              f"        {row['planned_moment']:+6.0f} / {row['delivered_moment']:+6.0f}           {cop:>6s}"
              f"        {math.degrees(row['torso_pitch']):5.1f}         {row['pitch_momentum']:+6.1f}")
    try:
        plant = foot_plant(result, step)
    except ConfigError as exc:  # a stance no longer than the foot plant
        print(f"no foot-plant split: {exc}")
    else:
        print(f"CoM velocity change x / z [m/s], foot plant (first {1e3 * FOOT_PLANT_TIME:.0f} ms) then the rest: "
              f"reference {plant.reference_plant[0]:+.2f} / {plant.reference_plant[2]:+.2f} then "
              f"{plant.reference_rest[0]:+.2f} / {plant.reference_rest[2]:+.2f}; robot {plant.robot_plant[0]:+.2f} / "
              f"{plant.robot_plant[2]:+.2f} then {plant.robot_rest[0]:+.2f} / {plant.robot_rest[2]:+.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
