"""``ljump simulate``: run the humanoid in MuJoCo under the whole-body controller.

``--scenario stand|squat|bounce``: controller demonstrations. ``--speed V``: steady running
(:mod:`ljump.sim.jump`); with ``--gap W`` / ``--plan DIR/result.json``: the run-jump-run.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

from ljump.errors import ConfigError, LjumpError

SCENARIO_CHOICES = ("stand", "squat", "bounce")  # = ljump.sim.scenarios.SCENARIOS (no import)
MAX_DURATION = 600.0  # [s] of simulated time


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register 'simulate'."""
    p = subparsers.add_parser("simulate", help="simulate the humanoid in MuJoCo under the whole-body controller")
    p.add_argument("--scenario", choices=SCENARIO_CHOICES, default=None,
                   help="controller demonstration: stand (5 s), squat (5 cm, 1 Hz CoM sinusoid), "
                        "bounce (5 in-place hops on a vertical SLIP orbit)")
    p.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: the scenario's)")
    p.add_argument("--out", metavar="DIR", default=None, help="write sim.json and sim_*.png here")
    p.add_argument("--video", metavar="FILE", default=None, help="write an MP4 of the run (offscreen)")
    p.add_argument("--speed", type=float, default=None,
                   help="run at this speed [m/s] (steady running, or the approach of a jump with --gap/--plan)")
    p.add_argument("--plan", metavar="RESULT_JSON", default=None,
                   help="jump: the thrust/landing of this 'ljump optimize' result (default: optimize at --speed)")
    p.add_argument("--gap", type=float, default=None, help="jump a pit this wide [m] (runway with a gap)")
    p.add_argument("--viewer", action="store_true", help="show the run in MuJoCo's interactive viewer")
    p.add_argument("--toe-off", action="store_true",
                   help="running and jumps: roll the stance foot onto its toes at the ankle's stop (default: flat "
                        "feet; the run-jump-run is tuned on flat feet)")
    p.add_argument("--model", metavar="MJCF", default=None,
                   help="running and jumps: a humanoid variant written by 'python models/build_humanoid.py --out' "
                        "(default: models/humanoid.xml)")
    return p


def _check(args: argparse.Namespace) -> None:
    running = args.speed is not None or args.plan is not None or args.gap is not None
    if args.scenario is None and not running:
        raise ConfigError(f"--scenario is required: choose from {', '.join(SCENARIO_CHOICES)} (or --speed / --plan to run)")
    if args.scenario is not None and running:
        raise ConfigError("--speed/--plan/--gap cannot be combined with --scenario")
    if args.toe_off and not running:
        raise ConfigError("toe_off=True is not allowed here: expected running (--speed, --gap or --plan), not a --scenario")
    if args.model is not None and not running:
        raise ConfigError(f"model={args.model!r} is not allowed here: expected running (--speed, --gap or --plan), not a --scenario")
    if args.model is not None and not Path(args.model).is_file():
        raise ConfigError(f"model={args.model!r} is not allowed: expected an existing MJCF file of the humanoid "
                          "(python models/build_humanoid.py --out FILE writes one)")
    if args.viewer and not running:
        raise LjumpError("--viewer is built for running (--speed/--plan) only; use --video FILE")
    if args.speed is not None and not (math.isfinite(args.speed) and 1.0 <= args.speed <= 10.0):
        raise ConfigError(f"speed={args.speed!r} is not allowed: expected a number in [1, 10] m/s")
    if args.gap is not None and not (math.isfinite(args.gap) and 0.0 < args.gap <= 10.0):
        raise ConfigError(f"gap={args.gap!r} is not allowed: expected a number in (0, 10] m")
    if args.plan is not None and not Path(args.plan).is_file():
        raise ConfigError(f"plan={args.plan!r} is not allowed: expected an existing result.json of 'ljump optimize'")
    if args.duration is not None and not (math.isfinite(args.duration) and 0.0 < args.duration <= MAX_DURATION):
        raise ConfigError(f"duration={args.duration!r} is not allowed: expected a number in (0, {MAX_DURATION:g}] s")
    if args.video is not None and Path(args.video).suffix.lower() != ".mp4":
        raise ConfigError(f"video={args.video!r} is not allowed: expected a file name ending in .mp4")


def run(args: argparse.Namespace, config: Any) -> int:
    """Simulate, print a summary, write sim.json + figures (and the video). 0 = completed."""
    _check(args)
    # Headless rendering must be chosen before MuJoCo is imported anywhere.
    os.environ.setdefault("MUJOCO_GL", "egl")
    if args.scenario is None:
        from ljump.sim.jump import run_command

        return run_command(args, config)
    from ljump.control.robot import JOINT_NAMES
    from ljump.sim.metrics import summary
    from ljump.sim.runner import run_scenario

    result, scenario = run_scenario(args.scenario, duration=args.duration, video=args.video)
    settle = getattr(scenario, "settle_time", 0.0)
    if settle >= result.sim_time:  # a very short run: measure from the start
        settle = 0.0
    standing = float(scenario.com_stand[2])
    doc = summary(result, tracking_from=settle, standing_height=standing)
    ticks = doc["controller_tick_ms"]
    track = doc["tracking"]
    lines = [
        f"scenario {result.scenario}: {'FELL at t = %.3f s' % result.fall_time if result.fell else 'completed'} "
        f"({result.sim_time:.2f} s simulated)",
        f"  CoM tracking after {settle:g} s: RMS {1e3 * track['com_rms']:.2f} mm "
        f"(z {1e3 * track['com_rms_z']:.2f} mm), max {1e3 * track['com_max']:.2f} mm",
        f"  controller tick: median {ticks['median']:.2f} ms, p95 {ticks['p95']:.2f} ms; "
        f"QP failures {result.qp_failures}; real-time factor {result.realtime_factor:.2f}",
        f"  peak |torque|/limit {result.max_torque_ratio:.2f}; min pelvis height {doc['min_pelvis_height']:.3f} m",
    ]
    if doc["flights"]:
        apexes = ", ".join(f"{100 * a:.1f}" for a in doc["apex_above_standing"])
        lines.append(f"  flights: {len(doc['flights'])}, apex above standing CoM [cm]: {apexes}")
    if args.video:
        lines.append(f"  wrote {args.video}")
    from ljump.sim.plots import save_sim_figures
    from ljump.sim.runner import finish_simulate

    return finish_simulate(lines, args.out, lambda out: save_sim_figures(result, out, JOINT_NAMES), doc,
                           result.fall_time if result.fell else None)
