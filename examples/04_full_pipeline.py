"""Example 4: the whole long-jump pipeline from Python, stage by stage.

What ``ljump optimize --speed 6 --out DIR`` does, written out so that each stage can be
inspected, changed or replaced:

1. configuration: the default YAML plus changes by dotted key (validated);
2. gait: the periodic 3D-SLIP run at the approach speed (its top of flight starts the jump);
3. thrust step: Table III terms plus one user term (the lift-off leg must point forward of the
   vertical by at most 24 deg: a hip range-of-motion limit), solved and reported;
4. landing step: from the apex after the thrust back to the gait's top of flight;
5. the same in one call (``ljump.optimize``) with the adaptive re-simulation of both steps;
6. the plan (one CoM reference with the contact schedule) and Figs 5-7.

Run:  python examples/04_full_pipeline.py [--fast] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import casadi as ca

import ljump

FAST = {"transcription.intervals": 14, "transcription.graded_intervals": 6}
MAX_LEG_LEAN = math.radians(24.0)  # [rad] lean of the leg behind the CoM at lift-off (free: ~25.5)


def leg_lean(q: Any) -> Any:
    """Angle of the leg (foot -> CoM) from the vertical in the sagittal plane [rad]."""
    d = q.com_position - q.foot_position
    return ca.atan2(d[0], d[2])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="coarse mesh")
    parser.add_argument("--speed", type=float, default=6.0, help="approach speed [m/s]")
    parser.add_argument("--out", default="out/example4", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)

    # 1. configuration
    cfg = ljump.load_config()
    if args.fast:
        cfg = ljump.update_config(cfg, FAST)
    print(f"vertical force bound {ljump.config_value(cfg, 'thrust.max_vertical_grf'):g} N "
          f"({cfg.thrust.grf_limit}), transcription {cfg.transcription.method} with "
          f"{cfg.transcription.intervals} intervals")

    # 2. gait
    gait = ljump.solve_gait(args.speed, cfg)
    print(f"gait at {args.speed:g} m/s: TOF height {gait.tof_position[2]:.3f} m, stance "
          f"{gait.stance_time:.3f} s, flight {gait.flight_time:.3f} s")

    # 3. thrust, with a user term
    lean = ljump.constraint("liftoff_leg_lean", leg_lean, at="liftoff", upper=MAX_LEG_LEAN)
    thrust = ljump.build_thrust(cfg, gait, hooks=[lean])
    t_sol = thrust.solve()
    t_sol.raise_for_status()
    print(f"\nthrust: {t_sol.status} in {t_sol.iterations} iterations, span estimate "
          f"{t_sol.terms['span'].value:.4f} m; lift-off leg lean "
          f"{math.degrees(t_sol.terms['liftoff_leg_lean'].value):.2f} deg (limit "
          f"{math.degrees(MAX_LEG_LEAN):g})")
    print(ljump.format_terms(t_sol))

    # 4. landing from the apex after the thrust
    apex_p, apex_v = ljump.apex_after(t_sol, thrust)
    landing = ljump.build_landing(cfg, gait, apex_p, apex_v)
    l_sol = landing.solve()
    l_sol.raise_for_status()
    print(f"\nlanding from the apex at x {apex_p[0]:.3f} m, z {apex_p[2]:.3f} m: {l_sol.status} "
          f"in {l_sol.iterations} iterations; active: {', '.join(l_sol.active)}")

    # 5. the same in one call, with re-simulation, spans and sensitivities
    result = ljump.optimize(args.speed, cfg, gait=gait, thrust_hooks=[lean])
    same = abs(result.thrust.terms["span"].value - t_sol.terms["span"].value)
    print(f"\nljump.optimize: total span {result.span['total']:.4f} m footprint to footprint "
          f"(thrust estimate {result.span['thrust_estimate']:.4f} m; same thrust optimum as "
          f"step 3 within {same:.1e} m)")
    print(ljump.format_report(result))

    # 6. plan and figures
    plan = ljump.build_plan(result)
    out.mkdir(parents=True, exist_ok=True)
    plan.to_npz(out / "trajectory.npz")
    figures = ljump.save_figures(result, out)
    print(f"\nplan: {plan.duration:.3f} s, {len(plan.contacts)} contacts:")
    for c in plan.contacts:
        print(f"  {c.step:8s} {c.foot:5s} foot at x {c.position[0]:7.3f} m, "
              f"{c.touchdown_time:6.3f} - {c.liftoff_time:6.3f} s")
    mid = plan.at(plan.duration / 2)
    print(f"reference at t = {plan.duration / 2:.3f} s: CoM {mid['com_position'].round(3)} m, "
          f"segment {mid['segment'].kind} ({mid['segment'].step})")
    print("wrote " + ", ".join(str(p) for p in [out / "trajectory.npz", *figures]))
    return 0 if same < 1e-4 else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ljump.LjumpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
