"""Example 9: how far a running stride moves when its flights aim higher or lower.

A long jumper reaches the board by lengthening or shortening the last strides. The humanoid's
approach has one handle on its stride: the height its flights aim at. At a given speed a lower
flight is a shorter stride. How much shorter depends on whether the stance delivers the push its
reference asks for. On flat feet the push ends at the ankle's range stop, and the liftoff falls
short of its reference (docs/humanoid-jump.md, fourteenth and thirty-second sessions). On feet
that roll onto their toes it does not.

This script runs the same jittered steady runs three times per seed: unaimed, and with the
flights after the running stances ``--stances`` aiming ``--delta`` m lower, then higher. An aim
moves three things together (``SlipRunPlanner.next_apex_offset``): the stance's apex aim, its
energy target, and the foot placement's apex error. For every seed and aim the script prints
how far each later touchdown's foot moved against the unaimed run, and how much the measured
flight apexes moved. It then prints the median shift per metre of aim per aimed flight, the
gain a stride trim works with (``RunnerSettings.stride_trim_gain``, the
:class:`ljump.control.runup.RunUp` stride trim, is its inverse) and the spread of that shift
over the seeds.

Run:  python examples/09_stride_response.py [--fast] [--seeds 0-5] [--delta 0.03] [--stances 2,3,4]
      [--feet flat,toe] [--workers 2] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

for _threads in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")  # one BLAS thread per process: runs repeat bit for bit

SPEED = 6.0  # [m/s]
JITTER = 0.05  # release velocity noise, std [m/s] (examples/05's)
GRAVITY = 9.81
FEET = ("flat", "toe")


@dataclass(frozen=True)
class Case:
    """One steady run: the feet (``flat`` or ``toe``), the release seed, the aim [m] of the
    flights after the stances ``aimed`` (0-based), and the simulated time [s]."""

    feet: str
    seed: int
    delta: float
    aimed: tuple[int, ...]
    duration: float


def run_case(case: Case) -> dict[str, Any]:
    """Simulate ``case``; its touchdown feet [m], times [s] and flight apexes [m]."""
    logging.disable(logging.WARNING)
    from ljump.control.step_planners import SlipRunPlanner
    from ljump.sim.jump import load_models, run_simulation, running_gains
    from ljump.sim.plans import running_gait
    from ljump.sim.robustness import jittered_release

    @dataclass
    class AimedRunPlanner(SlipRunPlanner):
        """SLIP running whose stances in ``aimed`` aim their flights ``delta`` m off the gait's
        TOF height (steer() runs at the liftoff before each stance)."""

        aimed: tuple[int, ...] = ()
        delta: float = 0.0

        def steer(self, index: int, leg: str, com: Any, vel: Any) -> None:
            self.next_apex_offset = self.delta if index in self.aimed else 0.0

    toe = case.feet == "toe"
    gait = running_gait(SPEED, com_offset=0.03 if toe else 0.0, toe_off=toe)
    result = run_simulation(gait, duration=case.duration, release_velocity=jittered_release(gait, case.seed, JITTER),
                            planner=AimedRunPlanner(gait, aimed=case.aimed, delta=case.delta),
                            gains=running_gains(toe), models=load_models(None, None))
    steps = result.steps
    return {"feet": case.feet, "seed": case.seed, "delta": case.delta, "fell": bool(result.sim.fell),
            "foot_x": [float(s.foot[0]) for s in steps],
            "touchdown_time": [float(s.touchdown_time) for s in steps],
            # the apex of the flight after each stance (ballistic from its liftoff)
            "apex": [float(s.liftoff_com[2] + max(float(s.liftoff_velocity[2]), 0.0) ** 2 / (2 * GRAVITY)) for s in steps]}


def shifts(run: dict[str, Any], base: dict[str, Any], count: int) -> tuple[list[float], list[float]]:
    """Touchdown foot x [m] and flight apex [m] of ``run`` minus ``base``'s, stance by stance."""
    n = min(len(run["foot_x"]), len(base["foot_x"]), count)
    return ([run["foot_x"][i] - base["foot_x"][i] for i in range(n)],
            [run["apex"][i] - base["apex"][i] for i in range(n)])


def summarize(runs: list[dict[str, Any]], aimed: tuple[int, ...]) -> list[str]:
    """The table lines: per seed and aim, the foot and apex shifts; per feet and aim sign, the
    median shift per metre of aim per aimed flight at the touchdown after the last aimed
    flight, and its range over the seeds."""
    base = {(r["feet"], r["seed"]): r for r in runs if r["delta"] == 0.0}
    last = max(aimed) + 1  # the touchdown after the last aimed flight
    lines = [f"touchdown foot shift against the unaimed run [m] (touchdowns 0-{last + 1}); apex shift [cm]"]
    per_flight: dict[tuple[str, int], list[float]] = {}
    for r in runs:
        if r["delta"] == 0.0:
            continue
        b = base[(r["feet"], r["seed"])]
        dx, da = shifts(r, b, last + 2)
        fell = " (fell)" if r["fell"] or b["fell"] else ""
        lines.append(f"  {r['feet']:4s} seed {r['seed']:2d} aim {100 * r['delta']:+.0f} cm{fell}: "
                     f"feet {' '.join(f'{x:+.2f}' for x in dx)} | apexes {' '.join(f'{100 * a:+.1f}' for a in da)}")
        if len(dx) > last and not fell:
            sign = 1 if r["delta"] > 0 else -1
            per_flight.setdefault((r["feet"], sign), []).append(dx[last] / (r["delta"] * len(aimed)))
    lines.append(f"shift at touchdown {last} per metre of aim per aimed flight [m/m] (median, range over the seeds):")
    for (feet, sign), gains in sorted(per_flight.items()):
        word = "higher" if sign > 0 else "lower"
        lines.append(f"  {feet:4s} aimed {word + ':':7s} {statistics.median(gains):5.1f} ({min(gains):.1f} to {max(gains):.1f}), "
                     f"{len(gains)} seeds")
    return lines


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-", 1)
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fast", action="store_true", help="one seed on flat feet, aims after stances 1 and 2")
    ap.add_argument("--seeds", default="0-5", help="release seeds, e.g. 0-5 or 0,3")
    ap.add_argument("--delta", type=float, default=0.03, help="the aim's size [m] (both signs are run)")
    ap.add_argument("--stances", default="2,3,4", help="the 0-based running stances whose flights aim")
    ap.add_argument("--feet", default="flat,toe", help="flat, toe or both")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", metavar="FILE", help="write the runs here")
    args = ap.parse_args(argv)
    try:
        seeds = _seeds(args.seeds)
    except ValueError:
        seeds = []
    if not seeds or min(seeds) < 0:
        print(f"error: seeds={args.seeds!r} is not allowed: expected seeds >= 0, e.g. 0-5 or 0,3", file=sys.stderr)
        return 2
    try:
        aimed = tuple(sorted({int(s) for s in args.stances.split(",")}))
    except ValueError:
        aimed = ()
    if not aimed or min(aimed) < 1:
        print(f"error: stances={args.stances!r} is not allowed: expected 0-based running stances from 1 on, e.g. 2,3,4",
              file=sys.stderr)
        return 2
    feet = tuple(f for f in args.feet.split(",") if f)
    if not feet or set(feet) - set(FEET):
        print(f"error: feet={args.feet!r} is not allowed: expected flat, toe or flat,toe", file=sys.stderr)
        return 2
    if not 0.0 < args.delta <= 0.1:
        print(f"error: delta={args.delta!r} is not allowed: expected an aim in (0, 0.1] m", file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f"error: workers={args.workers!r} is not allowed: expected a number >= 1", file=sys.stderr)
        return 2
    if args.fast:
        seeds, feet, aimed = seeds[:1], ("flat",), (1, 2)
    # touchdowns come every ~0.2 s; run two past the last aimed flight's touchdown
    duration = 0.6 + 0.21 * (max(aimed) + 3)
    cases = [Case(f, s, d, aimed, duration) for f in feet for s in seeds for d in (0.0, -args.delta, args.delta)]
    print(f"steady runs at {SPEED} m/s from jittered releases ({JITTER} m/s), seeds {seeds}, feet {', '.join(feet)}; "
          f"flights after stances {', '.join(map(str, aimed))} aimed {100 * args.delta:.0f} cm lower / higher; "
          f"{duration:.2f} s each", flush=True)
    with ProcessPoolExecutor(min(args.workers, len(cases))) as pool:
        runs = list(pool.map(run_case, cases))
    print("\n".join(summarize(runs, aimed)))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"args": vars(args), "aimed": aimed, "runs": runs}, fh)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
