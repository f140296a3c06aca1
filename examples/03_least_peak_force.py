"""Example 3: the least peak vertical force that still reaches a required span.

The paper asks "how far can the robot jump with at most 4 kN?". A designer sizing actuators
asks the converse: "what peak force does a 3.6 m jump need?", i.e.

    minimize  F    subject to   span(x) >= S,   F_z(x, t) <= F  over the stance,   Table III.

How it is solved here, and why it is sound. Let span*(F) be the optimal span of the paper's
problem with the force bound F (``thrust.max_vertical_grf``). Raising F only enlarges the
feasible set, so span*(F) never decreases; the least F whose best span reaches S is therefore
the root of span*(F) = S, and the optimal step there is the optimum of the min-F problem above
(any step with a smaller peak force has a span below S). By the envelope theorem the bound's
multiplier is d span*/dF, which every solve reports (``sol.terms["max_vertical_grf"]
.sensitivity``). So the script runs a safeguarded Newton iteration on F: one warm-started IPOPT
solve per step with ``problem.set_bounds`` (no rebuild), keeping a bracket [F_lo, F_hi] and
bisecting if a Newton step leaves it. An epigraph NLP with F as a decision variable would give
the same point, but needs an extra decision variable in the step problem; the inversion uses
only the public verbs and checks itself: at the answer the force bound is active, the span
equals S, and 0.5% less force falls short of S.

The bounded force is the one ``thrust.grf_limit`` selects (default "spring": the vertical
leg-spring force f_s r_z; "total" includes the passive foot-plant peak).

Run:  python examples/03_least_peak_force.py [--fast] [--span S]
"""

from __future__ import annotations

import argparse
import sys

import ljump

FAST = {"transcription.intervals": 14, "transcription.graded_intervals": 6}
TERM = "max_vertical_grf"  # the named force bound of the thrust step


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="coarse mesh")
    parser.add_argument("--speed", type=float, default=6.0, help="approach speed [m/s]")
    parser.add_argument("--span", type=float, default=3.6,
                        help="required thrust-stage span estimate [m]")
    parser.add_argument("--tol", type=float, default=1e-4, help="span tolerance [m]")
    args = parser.parse_args(argv)

    cfg = ljump.load_config()
    if args.fast:
        cfg = ljump.update_config(cfg, FAST)
    gait = ljump.solve_gait(args.speed, cfg)
    problem = ljump.build_thrust(cfg, gait)

    def solve(force: float, warm: ljump.StepSolution | None) -> ljump.StepSolution:
        problem.set_bounds(TERM, upper=force)  # a bound change: same NLP, no rebuild
        sol = problem.solve(warm_start=warm)
        sol.raise_for_status()
        return sol

    target = args.span
    force = cfg.thrust.max_vertical_grf
    lo, hi = 0.0, float("inf")  # bracket: span*(lo) < S <= span*(hi)
    sol = solve(force, None)
    print(f"required span {target:g} m at {args.speed:g} m/s (grf_limit "
          f"{cfg.thrust.grf_limit})\n")
    print(f"{'it':>3s} {'F bound [N]':>12s} {'span [m]':>9s} {'dspan/dF [m/kN]':>15s} "
          f"{'step':>9s} {'time [s]':>8s}")
    for it in range(1, 31):
        span = sol.terms["span"].value
        slope = sol.terms[TERM].sensitivity  # d span* / dF [m/N]
        if span >= target:
            hi = min(hi, force)
        else:
            lo = max(lo, force)
        converged = abs(span - target) <= args.tol
        step = "done" if converged else ""
        if not converged:
            newton = force + (target - span) / slope if slope > 0 else float("nan")
            if lo < newton < hi:
                force, step = newton, "newton"
            else:  # no slope (bound inactive) or a step out of the bracket: bisect or expand
                force, step = ((lo + hi) / 2, "bisect") if hi < float("inf") else (2 * force,
                                                                                   "expand")
        print(f"{it:3d} {sol.terms[TERM].upper:12.2f} {span:9.5f} {1e3 * slope:15.4f} "
              f"{step:>9s} {sol.solve_time:8.2f}")
        if converged:
            break
        sol = solve(force, sol)  # warm start from the previous bound's optimum
    else:
        print("no convergence in 30 iterations", file=sys.stderr)
        return 1

    best = sol.terms[TERM].upper
    print(f"\nleast peak vertical force for a {target:g} m span: {best:.1f} N "
          f"({best / (cfg.model.m * cfg.model.g):.2f} body weights; the configured bound is "
          f"{cfg.thrust.max_vertical_grf:g} N)")
    p = sol.parameters
    print(f"step: theta {p.theta:.4f} rad, phi {p.phi:.4f} rad, l_td {p.l_td:.4f} m, "
          f"k_s {p.k_s:.0f} N/m, b_a {p.b_a:.4f} m/rad, stance {sol.stance_time:.4f} s")
    print("active terms: " + ", ".join(sol.active))

    # Self-check: 0.5% less force must not reach the span.
    less = solve(0.995 * best, sol)
    short = less.terms["span"].value
    ok = sol.terms[TERM].active and short < target
    print(f"check: with {0.995 * best:.1f} N the best span is {short:.5f} m < {target:g} m: "
          f"{'OK' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ljump.LjumpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
