"""Example 1: a friction cone on the thrust step, and the span lost as the ground gets slippery.

The thrust step of the paper maximizes the span with a bounded vertical force, but nothing stops
the leg from pushing sideways or backwards as hard as it likes. On a real floor the horizontal
force is limited by friction:

    ||F_xy|| <= mu F_z        at every point of the thrust stance.

Below we write that cone ourselves as a named constraint (six lines, :func:`friction_cone`),
solve the thrust step for mu from 1.2 down to 0.4, and print and plot the span against mu.
The force is the leg-spring force f_s r_hat (``q.spring_grf``), whose direction is the leg's:
the cone then limits how far the leg may lean, ||F_xy|| / F_z = tan(leg angle from vertical).
(The total GRF ``q.grf`` also carries the passive foot-plant impact of the foot mass m2, whose
horizontal-to-vertical ratio reaches ~2.4 at 6 m/s, set by the touchdown velocity: with a cone
of mu = 1.2 on it IPOPT finds no solution. ``thrust.terms.friction_cone.force: total``
selects it.)

The same cone is built in: ``--set thrust.terms.friction_cone.mu=0.4`` (YAML
``thrust.terms.friction_cone.mu``). The script checks that both give the same optimum.

Run:  python examples/01_friction_cone.py [--fast] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import casadi as ca

import ljump

#: coarse settings for a quick run (the tests use them): a shorter stance mesh.
FAST = {"transcription.intervals": 14, "transcription.graded_intervals": 6}
MUS = (1.2, 1.0, 0.8, 0.7, 0.6, 0.55, 0.5, 0.475, 0.45, 0.425, 0.4)
MUS_FAST = (1.2, 0.6, 0.5, 0.45, 0.4)


def friction_cone(mu: float) -> Any:
    """||F_xy|| <= mu F_z on the leg-spring force, written as a margin in newtons."""

    def margin(q: Any) -> Any:
        f = q.spring_grf                       # [N] (3), the force on the ground along the leg
        return mu * f[2] - ca.sqrt(f[0] ** 2 + f[1] ** 2 + 1.0) + 1.0   # smooth at F = 0

    # f_s = 0 at touchdown by construction: skip the end points (no zero rows in the NLP)
    return ljump.constraint("my_friction_cone", margin, at="path", lower=0.0, scale=1e3,
                            interior_only=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="coarse mesh, fewer mu values")
    parser.add_argument("--out", default="out/example1", help="directory for the PNG")
    parser.add_argument("--speed", type=float, default=6.0, help="approach speed [m/s]")
    args = parser.parse_args(argv)

    cfg = ljump.load_config()
    if args.fast:
        cfg = ljump.update_config(cfg, FAST)
    mus = MUS_FAST if args.fast else MUS
    gait = ljump.solve_gait(args.speed, cfg)

    # Without the cone, for reference.
    free = ljump.build_thrust(cfg, gait).solve()
    free.raise_for_status()  # InfeasibleError / SolverError naming the violated terms
    span_free = free.terms["span"].value
    print(f"thrust step at {args.speed:g} m/s without friction limit: span {span_free:.4f} m")
    print(f"\n{'mu':>5s} {'span [m]':>9s} {'lost [cm]':>9s} {'cone':>7s} {'theta [deg]':>11s} "
          f"{'iter':>5s} {'time [s]':>8s}")
    spans: list[float] = []
    previous = None  # warm starts need the same NLP layout: start from the first cone solve
    for mu in mus:
        start = time.perf_counter()
        problem = ljump.build_thrust(cfg, gait, hooks=[friction_cone(mu)])
        sol = problem.solve(warm_start=previous)  # from the neighbouring mu's optimum
        sol.raise_for_status()
        previous = sol
        cone = sol.terms["my_friction_cone"]
        span = sol.terms["span"].value
        spans.append(span)
        print(f"{mu:5.3f} {span:9.4f} {round(100 * (span_free - span), 2) + 0.0:9.2f} "
              f"{'active' if cone.active else '-':>7s} "
              f"{math.degrees(sol.parameters.theta):11.2f} {sol.iterations:5d} "
              f"{time.perf_counter() - start:8.2f}")

    # The built-in YAML term is the same constraint: it must reach the same optimum.
    yaml_cfg = ljump.update_config(cfg, {"thrust.terms.friction_cone.mu": mus[-1]})
    builtin = ljump.build_thrust(yaml_cfg, gait).solve()
    builtin.raise_for_status()
    diff = abs(builtin.terms["span"].value - spans[-1])
    print(f"\nbuilt-in thrust.terms.friction_cone.mu={mus[-1]:g}: span "
          f"{builtin.terms['span'].value:.4f} m (differs from the hand-written cone by "
          f"{diff:.1e} m)")
    print("\nterms of the mu = %g optimum:" % mus[-1])
    print(ljump.format_terms(builtin))

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "span_vs_mu.png"
    plot(mus, spans, span_free, png)
    print(f"\nwrote {png}")
    return 0 if diff < 1e-3 else 1


def plot(mus: tuple[float, ...], spans: list[float], span_free: float, path: Path) -> None:
    """Span [m] against mu, with the unconstrained span as a dashed line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(mus, spans, "o-", label="with friction cone")
    ax.axhline(span_free, ls="--", color="gray", label="no friction limit")
    ax.set_xlabel("friction coefficient mu [-]")
    ax.set_ylabel("thrust-stage span estimate [m]")
    ax.set_title("Span vs friction (leg-spring force cone)")
    ax.invert_xaxis()
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ljump.LjumpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
