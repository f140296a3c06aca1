"""``ljump gait --speed V [--json]``: the steady-state 3D-SLIP running gait at V m/s.

Prints the top-of-flight state, the touchdown parameters and the step's timing and forces,
or with ``--json`` the ``{"speed": V, "gait": {...}}`` object of DESIGN section 8.
CasADi is imported inside :func:`run` only, so ``ljump --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from ljump.config import Config
    from ljump.gait.running import Gait


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register the 'gait' subcommand (--speed required, --json)."""
    p = subparsers.add_parser(
        "gait", help="solve the periodic 3D-SLIP running gait at a forward speed")
    # Parsed as text so a bad value becomes a ConfigError naming the key (exit status 2).
    p.add_argument("--speed", required=True, metavar="V",
                   help="forward running speed [m/s], 0 < V <= 12 (verified 3-8)")
    p.add_argument("--json", action="store_true",
                   help='print {"speed": V, "gait": {...}} as JSON instead of a table')
    return p


def _settings_and_params(config: Any) -> tuple[Any, Any]:
    from ljump.gait.settings import GaitSettings
    from ljump.templates.params import ModelParams

    settings = getattr(config, "gait", None)
    params = getattr(config, "model", None)
    return (settings if isinstance(settings, GaitSettings) else GaitSettings(),
            params if isinstance(params, ModelParams) else ModelParams())


def run(args: argparse.Namespace, config: "Config") -> int:
    """Solve and print the gait; LjumpError subclasses propagate to the CLI (exit 2)."""
    from ljump.gait.running import solve_gait, validate_speed

    speed = validate_speed(args.speed)
    settings, params = _settings_and_params(config)
    gait = solve_gait(speed, settings, params)
    if args.json:
        sys.stdout.write(json.dumps({"speed": speed, "gait": gait.to_dict()}, indent=2) + "\n")
    else:
        sys.stdout.write(format_gait(gait) + "\n")
    return 0


def format_gait(gait: "Gait") -> str:
    """Readable multi-line table of a gait (degrees for angles, kN/m for stiffness)."""
    def vec(v: Any, unit: str) -> str:
        return "[" + ", ".join(f"{x:+.4f}" for x in v) + f"] {unit}"

    rows = [
        (f"3D-SLIP running gait at {gait.speed:g} m/s ({gait.leg} stance leg)", ""),
        ("TOF position", vec(gait.tof_position, "m")),
        ("TOF velocity", vec(gait.tof_velocity, "m/s")),
        ("theta (touchdown, from vertical)", f"{math.degrees(gait.theta):.2f} deg"),
        ("phi (touchdown, lateral)", f"{math.degrees(gait.phi):.2f} deg"),
        ("l_TD (hip to foot)", f"{gait.l_td:.4f} m"),
        ("k_s (leg stiffness)", f"{gait.k_s / 1e3:.2f} kN/m"),
        ("p_hip", vec(gait.p_hip, "m")),
        ("touchdown CoM height", f"{gait.touchdown_height:.4f} m"),
        ("touchdown span (CoM to foot, x)", f"{gait.touchdown_span:.4f} m"),
        ("foot position", vec(gait.foot_position, "m")),
        ("stance time", f"{gait.stance_time * 1e3:.1f} ms"),
        ("flight time (per step)", f"{gait.flight_time * 1e3:.1f} ms"),
        ("step length / width", f"{gait.step_length:.3f} m / {gait.step_width:.3f} m"),
        ("peak vertical GRF", f"{gait.peak_vertical_grf / 1e3:.3f} kN"),
        ("min CoM height in stance", f"{gait.min_com_height:.4f} m"),
        ("periodicity error (adaptive)", f"{gait.periodicity_error:.1e}"),
    ]
    width = max(len(k) for k, _ in rows[1:])
    lines = [rows[0][0]]
    lines += [f"  {k:<{width}}  {v}" for k, v in rows[1:]]
    return "\n".join(lines)
