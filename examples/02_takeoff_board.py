"""Example 2: a takeoff board and an obstacle to clear in flight.

A long jumper must plant the thrust foot on the board, not where the optimizer likes best, and
here the CoM must also pass above a bar during the flight. Both are built-in terms switched on
from the config, exactly as from YAML or the command line::

    thrust:
      terms:
        board:    {x: 1.45, half_width: 0.0}          # thrust foot at world x = 1.45 m
        obstacle: {x_start: 2.6, x_end: 3.2, min_com_height: 1.32}

    ljump optimize --speed 6 --set thrust.terms.board.x=1.45 \\
        --set thrust.terms.obstacle.x_start=2.6 --set thrust.terms.obstacle.x_end=3.2 \\
        --set thrust.terms.obstacle.min_com_height=1.32

World x is measured from the gait's top of flight before the thrust step (x = 0). The
obstacle term is exact for a ballistic flight: the CoM height is a concave parabola in x, so it
is lowest over [x_start, x_end] at an end point; the term bounds the closed-form height at both
ends, computed from the liftoff state (no flight samples to slip between).

The script solves the jump (gait, thrust, landing, re-simulation) with and without the two
terms, prints the spans and the terms, and checks the clearance on the adaptive re-simulation.

Run:  python examples/02_takeoff_board.py [--fast] [--board X] [--bar X0 X1 H]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import ljump

FAST = {"transcription.intervals": 14, "transcription.graded_intervals": 6}


def com_height_at(x: float, p: np.ndarray, v: np.ndarray, g: float) -> float:
    """CoM height [m] of the ballistic flight from (p, v) when it passes world x [m]."""
    t = (x - p[0]) / v[0]
    return float(p[2] + v[2] * t - 0.5 * g * t * t)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="coarse mesh")
    parser.add_argument("--speed", type=float, default=6.0, help="approach speed [m/s]")
    parser.add_argument("--board", type=float, default=1.45, help="board x [m]")
    parser.add_argument("--bar", type=float, nargs=3, default=(2.6, 3.2, 1.32),
                        metavar=("X_START", "X_END", "HEIGHT"),
                        help="obstacle extent [m] and the CoM height required over it [m]")
    args = parser.parse_args(argv)

    cfg = ljump.load_config()
    if args.fast:
        cfg = ljump.update_config(cfg, FAST)
    gait = ljump.solve_gait(args.speed, cfg)

    free = ljump.optimize(args.speed, cfg, gait=gait)
    x0, x1, h = args.bar
    constrained_cfg = ljump.update_config(cfg, {
        "thrust.terms.board.x": args.board,
        "thrust.terms.obstacle.x_start": x0, "thrust.terms.obstacle.x_end": x1,
        "thrust.terms.obstacle.min_com_height": h})
    jump = ljump.optimize(args.speed, constrained_cfg, gait=gait)

    g = cfg.model.g
    print(f"{'':28s} {'free':>9s} {'board+bar':>9s}")
    for label, key in (("takeoff span [m]", "takeoff"), ("flight span [m]", "flight"),
                       ("touchdown span [m]", "touchdown"), ("total span [m]", "total")):
        print(f"{label:28s} {free.span[key]:9.4f} {jump.span[key]:9.4f}")
    rows = (("thrust foot x [m]", lambda r: r.thrust_sim.foot_position[0]),
            ("liftoff CoM x [m]", lambda r: r.thrust_sim.liftoff_position[0]),
            ("CoM height at bar start [m]",
             lambda r: com_height_at(x0, r.thrust_sim.liftoff_position,
                                     r.thrust_sim.liftoff_velocity, g)),
            ("CoM height at bar end [m]",
             lambda r: com_height_at(x1, r.thrust_sim.liftoff_position,
                                     r.thrust_sim.liftoff_velocity, g)),
            ("takeoff angle [deg]",
             lambda r: np.degrees(np.arctan2(r.thrust_sim.liftoff_velocity[2],
                                             np.hypot(*r.thrust_sim.liftoff_velocity[:2])))))
    for label, get in rows:
        print(f"{label:28s} {get(free):9.4f} {get(jump):9.4f}")
    print(f"\nboard at x = {args.board:g} m; bar over x in [{x0:g}, {x1:g}] m, CoM >= {h:g} m")
    print("\nthrust terms with the board and the bar:")
    print(ljump.format_terms(jump.thrust))

    # Independent check on the adaptive re-simulation (not the NLP's own numbers).
    sim = jump.thrust_sim
    clear = min(com_height_at(x, sim.liftoff_position, sim.liftoff_velocity, g)
                for x in np.linspace(x0, x1, 201))
    on_board = abs(sim.foot_position[0] - args.board)
    ok = clear >= h - 1e-3 and on_board <= 1e-3 and sim.liftoff_position[0] <= x0
    print(f"\nre-simulated: lowest CoM over the bar {clear:.4f} m (required {h:g}), foot "
          f"{on_board * 1e3:.2f} mm from the board: {'OK' if ok else 'VIOLATED'}")
    terms = jump.thrust.terms
    print(f"sensitivities of the thrust span estimate: d span / d board x = "
          f"{terms['board'].sensitivity:+.2f} m/m, d span / d bar height = "
          f"{terms['obstacle_clearance'].sensitivity:+.2f} m/m")
    print(f"span cost of the board and the bar: "
          f"{100 * (free.span['total'] - jump.span['total']):.1f} cm")
    return 0 if ok else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ljump.LjumpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
