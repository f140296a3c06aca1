"""The jump's approach stance by stance (thirty-eighth session, docs/humanoid-jump.md).

A run-jump-run's running stances (the jump's gait, its CoM 3 cm above the template point) on
a flat runway, released as examples/05 releases its jumps (``jittered_release``, 5 cm/s),
run for ``--stances`` stances with no thrust and no re-solve. It prints, per stance index,
the median over the seeds of the torso pitch at the touchdown [deg], the pitch momentum at
the liftoff [kg m²/s], the liftoff's forward and vertical speed and the reference's vertical
speed [m/s]: whether the approach has settled by the stance the thrust comes after.

    python docs/screens/approach_by_stance.py --seeds 12 [--approach-speed-error 0.3]
"""

from __future__ import annotations

import argparse
import logging
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from batches05 import load_batches


def approach(seed: int, stances: int, speed_error: float, jitter: float) -> tuple[int, bool, list[dict[str, float]]]:
    """One approach of ``stances`` running stances, released with ``jitter`` [m/s] of noise:
    (seed, fell, per-stance records)."""
    logging.disable(logging.WARNING)
    from ljump.control.running import RunnerSettings
    from ljump.control.step_planners import JumpPlanner, SlipRunPlanner
    from ljump.sim.jump import PLAN_OFFSET, load_models, run_simulation, running_gains
    from ljump.sim.plans import jump_plan
    from ljump.sim.robustness import jittered_release

    setup = jump_plan(6.0)
    planner = JumpPlanner.from_plan(setup.plan, SlipRunPlanner(setup.gait), stances, PLAN_OFFSET)
    planner.replan = None  # no thrust comes: the run stops at the stance before it
    result = run_simulation(
        setup.gait, duration=stances * setup.gait.step_time + 1.5, planner=planner, models=load_models(None, None),
        stop_after_steps=stances, gains=running_gains(False),
        settings=RunnerSettings(approach_speed_error=speed_error),
        release_velocity=jittered_release(setup.gait, seed, jitter, speed_error))
    records = []
    for step in result.steps:
        touchdown = result.tick(step.touchdown_time)
        liftoff = min(result.tick(step.liftoff_time), len(result.torso_pitch) - 1)
        records.append({
            "touchdown_pitch": float(np.degrees(result.torso_pitch[touchdown])),
            "liftoff_k_y": float(result.angular_momentum[liftoff, 1]),
            "liftoff_vx": float(step.liftoff_velocity[0]),
            "liftoff_vz": float(step.liftoff_velocity[2]),
            "reference_vz": float(step.reference_liftoff_velocity[2]),
        })
    return seed, bool(result.sim.fell), records


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=12, help="seeds 0..N-1")
    ap.add_argument("--stances", type=int, default=10, help="running stances per approach")
    ap.add_argument("--approach-speed-error", type=float, default=0.0, help="held off the gait's speed [m/s]")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    jitter = load_batches().JITTER  # examples/05's
    jobs: list[Any] = [(seed, args.stances, args.approach_speed_error, jitter) for seed in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(approach, *zip(*jobs)))
    print(f"fell: {[seed for seed, fell, _ in rows if fell] or 'none'}")
    print("stance index      " + " ".join(f"{i:6d}" for i in range(args.stances)))
    for key in ("touchdown_pitch", "liftoff_k_y", "liftoff_vx", "liftoff_vz", "reference_vz"):
        cells = []
        for i in range(args.stances):
            values = [records[i][key] for _, _, records in rows if len(records) > i]
            cells.append(f"{np.median(values):6.2f}" if values else "     -")
        print(f"{key:17s} " + " ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
