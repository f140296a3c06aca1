"""``ljump simulate``: run the humanoid in MuJoCo under the whole-body controller.

Built so far: ``--scenario stand|squat|bounce`` (controller demonstrations). Running jumps from
``--speed`` / ``--plan`` (and ``--gap``, ``--viewer``) are not built yet and say so.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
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
    p.add_argument("--speed", type=float, default=None, help="approach speed of a running jump [m/s] (not built yet)")
    p.add_argument("--plan", metavar="RESULT_JSON", default=None, help="jump plan to track (not built yet)")
    p.add_argument("--gap", type=float, default=None, help="gap width to jump [m] (not built yet)")
    p.add_argument("--viewer", action="store_true", help="interactive viewer (not built yet)")
    return p


def _check(args: argparse.Namespace) -> None:
    if args.scenario is None:
        if args.speed is not None or args.plan is not None or args.gap is not None:
            raise LjumpError("simulating a running jump (--speed/--plan/--gap) is not built yet; "
                             f"use --scenario {{{','.join(SCENARIO_CHOICES)}}}")
        raise ConfigError(f"--scenario is required: choose from {', '.join(SCENARIO_CHOICES)}")
    if args.speed is not None or args.plan is not None or args.gap is not None:
        raise ConfigError("--speed/--plan/--gap cannot be combined with --scenario")
    if args.viewer:
        raise LjumpError("--viewer is not built yet; use --video FILE")
    if args.duration is not None and not (math.isfinite(args.duration) and 0.0 < args.duration <= MAX_DURATION):
        raise ConfigError(f"duration={args.duration!r} is not allowed: expected a number in (0, {MAX_DURATION:g}] s")
    if args.video is not None and Path(args.video).suffix.lower() != ".mp4":
        raise ConfigError(f"video={args.video!r} is not allowed: expected a file name ending in .mp4")


def run(args: argparse.Namespace, config: Any) -> int:
    """Simulate, print a summary, write sim.json + figures (and the video). 0 = completed."""
    _check(args)
    # Headless rendering must be chosen before MuJoCo is imported anywhere.
    os.environ.setdefault("MUJOCO_GL", "egl")
    from ljump.control.robot import JOINT_NAMES
    from ljump.io import write_json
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
    if args.out:
        from ljump.sim.plots import save_sim_figures

        out = Path(args.out)
        save_sim_figures(result, out, JOINT_NAMES)
        write_json(out / "sim.json", doc)  # last: its presence means the run finished
        lines.append(f"  wrote {out / 'sim.json'} and sim_com.png, sim_grf.png, sim_torques.png")
    sys.stdout.write("\n".join(lines) + "\n")
    if result.fell:
        sys.stderr.write(f"error: the robot fell at t = {result.fall_time:.3f} s\n")
        return 1
    return 0
