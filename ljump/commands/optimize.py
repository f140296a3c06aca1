"""``ljump optimize``: gait, thrust and landing NLPs, checked, reported and saved."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

TRANSCRIPTIONS = ("collocation", "multiple_shooting")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register 'optimize'."""
    p = subparsers.add_parser("optimize", help="optimize the thrust and landing steps of a "
                              "running long jump (paper Section III)")
    p.add_argument("--speed", type=float, required=True, help="approach speed [m/s]")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="write result.json, trajectory.npz and Figs 5-7 here")
    p.add_argument("--transcription", choices=TRANSCRIPTIONS, default=None,
                   help="override transcription.method")
    p.add_argument("--json", action="store_true", help="print result.json instead of the table")
    return p


def run(args: argparse.Namespace, config: Any) -> int:
    """Solve, report, and (with --out) write the outputs; nothing is written on failure."""
    from ljump.gait.running import validate_speed
    from ljump.io import to_jsonable, write_json
    from ljump.jump.pipeline import optimize_jump
    from ljump.jump.plan import build_plan
    from ljump.jump.report import format_report, result_dict

    result = optimize_jump(validate_speed(args.speed), config, transcription=args.transcription)
    doc = result_dict(result)
    if args.json:
        import json

        sys.stdout.write(json.dumps(to_jsonable(doc), indent=2) + "\n")
    else:
        sys.stdout.write(format_report(result) + "\n")
    if args.out:
        from ljump.plots import save_figures

        out = Path(args.out)
        plan = build_plan(result)
        bounds = {"min_com_height": config.thrust.min_com_height,
                  "max_liftoff_leg_length": config.thrust.max_liftoff_leg_length,
                  "min_touchdown_leg_length": config.landing.min_touchdown_leg_length,
                  "max_vertical_grf": config.thrust.max_vertical_grf,
                  "grf_limit": config.thrust.grf_limit}
        plan.to_npz(out / "trajectory.npz")
        save_figures(plan, bounds, out)
        write_json(out / "result.json", doc)  # last: its presence means the run completed
        if not args.json:
            sys.stdout.write(f"wrote {out / 'result.json'}, trajectory.npz, fig5-7 PNGs\n")
    return 0
