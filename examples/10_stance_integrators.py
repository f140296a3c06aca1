"""Example 10: which integrator a Long Jump stance needs, and what IPOPT's BLAS threads buy.

Every optimum is re-simulated with an adaptive integrator, and the paper's method (single
shooting, the bench's baseline) simulates the stance at every point it tries. This script
answers two questions about that machinery on the 6 m/s optimum:

1. **Is the stance stiff?** It prints the largest eigenvalue of the stance Jacobian along the
   thrust and the landing, and re-simulates each with Radau (implicit, exact Jacobian) and
   DOP853 (explicit) at rtol 1e-10: wall time, accepted steps and the liftoff state's distance
   from an rtol-1e-13 DOP853 run. A stance whose steps are set by accuracy, not stability,
   is not stiff at that tolerance.
2. ``--baseline``: **what the integrator does to the paper's method**: the bench's baseline
   (``ljump.bench.baseline``) run with each, alternated, ``--repeats`` times: median time,
   iterations, simulations, span and parameters.
3. ``--threads``: **what a second BLAS thread in IPOPT buys**: the thrust's cold solve with
   IPOPT's BLAS limited to one thread (as ljump runs it, :func:`ljump.threads.one_thread`) and
   unlimited, alternated, ``--repeats`` times, wall and CPU time; ``--busy`` runs a busy loop on
   another core meanwhile, as a shared machine does.

Run:  python examples/10_stance_integrators.py [--fast] [--baseline] [--threads [--busy]] [--repeats 3]
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

import ljump.transcription.problem as nlp_problem
from ljump import load_config, update_config
from ljump.bench.baseline import solve_thrust_single_shooting
from ljump.integrate import stance_jacobian
from ljump.jump import pipeline
from ljump.jump.simulate import SimulatedStep, stance_function

FAST = {"transcription.intervals": 14, "transcription.graded_intervals": 6}
SPEED = 6.0  # [m/s]
METHODS = ("Radau", "DOP853")


def timed(call: Callable[[], Any]) -> tuple[float, float, Any]:
    """(wall [s], CPU [s], result) of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = call()
    return time.perf_counter() - wall, time.process_time() - cpu, out


def largest_eigenvalues(cfg: Any, sim: SimulatedStep) -> np.ndarray:
    """|largest eigenvalue| [1/s] of the stance Jacobian at each of ``sim``'s samples."""
    jacobian = stance_jacobian(stance_function("long_jump", cfg.model), sim.stance_parameters)
    return np.array([np.max(np.abs(np.linalg.eigvals(jacobian(x)))) for x in sim.x])


def stiffness(result: Any, cfg: Any) -> None:
    thrust_spec = pipeline.thrust_spec(result.gait, cfg)
    apex_p, apex_v = pipeline.apex_after(result.thrust_sim, cfg.model.g)
    steps = (("thrust", result.thrust, thrust_spec), ("landing", result.landing, pipeline.landing_spec(apex_p, apex_v, cfg)))
    print("stance    method  rtol   wall [ms]  steps  liftoff state vs DOP853 rtol 1e-13")
    for name, sol, spec in steps:
        reference = pipeline.resimulate(sol, spec, cfg.model, method="DOP853", rtol=1e-13)
        ref_state = np.concatenate([reference.liftoff_position, reference.liftoff_velocity])
        for method in METHODS:
            wall, _, sim = timed(lambda: pipeline.resimulate(sol, spec, cfg.model, method=method))
            error = np.max(np.abs(np.concatenate([sim.liftoff_position, sim.liftoff_velocity]) - ref_state))
            print(f"{name:9s} {method:7s} 1e-10 {wall * 1e3:9.1f}  {sim.n_steps:5d}  {error:.1e}")
        eig = largest_eigenvalues(cfg, reference)
        worst = int(np.argmax(eig))
        print(f"{name:9s} largest |eigenvalue| of the Jacobian: {eig[worst]:.0f} 1/s at "
              f"{reference.t[worst] * 1e3:.0f} ms (touchdown {eig[0]:.0f}, median {np.median(eig):.0f}); "
              f"DOP853's stability bound ~{3.3 / eig[worst] * 1e3:.1f} ms per step")


def baseline(result: Any, cfg: Any, repeats: int) -> None:
    spec = pipeline.thrust_spec(result.gait, cfg)
    runs: dict[str, list[Any]] = {m: [] for m in METHODS}
    for _ in range(repeats):
        for method in METHODS:
            runs[method].append(timed(lambda: solve_thrust_single_shooting(
                spec, cfg, float(result.gait.touchdown_span), method=method)))
    print("\npaper method (single shooting + SLSQP), alternated:")
    for method, samples in runs.items():
        res = samples[-1][2]
        print(f"  {method:7s} median {statistics.median(s[0] for s in samples):.2f} s over {repeats}; "
              f"{res.iterations} it, {res.simulations} sims, span {res.span:.10f} m, converged {res.success}")
    radau, dop = runs["Radau"][-1][2], runs["DOP853"][-1][2]
    print(f"  span difference {abs(radau.span - dop.span):.1e} m; parameters within "
          f"{np.max(np.abs(radau.parameters - dop.parameters) / np.abs(radau.parameters)):.1e} (relative)")


def spin() -> None:  # pragma: no cover - a busy core for --busy
    while True:
        pass


@contextlib.contextmanager
def busy_core(enabled: bool) -> Iterator[None]:
    if not enabled:
        yield
        return
    process = multiprocessing.Process(target=spin, daemon=True)
    process.start()
    try:
        yield
    finally:
        process.terminate()


def threads(result: Any, cfg: Any, repeats: int, busy: bool) -> None:
    tr = pipeline.make_transcription(cfg.transcription, cfg.transcription.method)
    problem = pipeline.build_thrust(result.gait, cfg, tr, ())
    problem.solve()  # builds the solver, loads IPOPT and its BLAS
    # ljump always limits IPOPT's BLAS; to time it unlimited the example swaps the limit out
    limited = nlp_problem.one_thread
    samples: dict[str, list[tuple[float, float, Any]]] = {"one thread (ljump)": [], "unlimited": []}
    with busy_core(busy):
        for _ in range(repeats):
            for label in samples:
                nlp_problem.one_thread = limited if label.startswith("one") else contextlib.nullcontext
                try:
                    samples[label].append(timed(problem.solve))
                finally:
                    nlp_problem.one_thread = limited
    print(f"\nthrust cold solve, IPOPT's BLAS threads{' (another core busy)' if busy else ''}, alternated:")
    for label, runs in samples.items():
        print(f"  {label:18s} wall {statistics.median(r[0] for r in runs) * 1e3:6.0f} ms, "
              f"CPU {statistics.median(r[1] for r in runs) * 1e3:6.0f} ms (medians of {repeats})")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="coarse mesh")
    parser.add_argument("--baseline", action="store_true", help="also time the paper method with each integrator")
    parser.add_argument("--threads", action="store_true", help="also time the thrust solve on one BLAS thread and unlimited")
    parser.add_argument("--busy", action="store_true", help="with --threads: keep another core busy meanwhile")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of each timing (default 3)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        print(f"error: repeats={args.repeats!r} is not allowed: expected a whole number >= 1", file=sys.stderr)
        return 2
    if args.busy and not args.threads:
        print("error: busy=True is not allowed without --threads: it loads a core during the thread timings",
              file=sys.stderr)
        return 2
    cfg = load_config()
    if args.fast:
        cfg = update_config(cfg, FAST)
    result = pipeline.optimize_jump(SPEED, cfg)
    stiffness(result, cfg)
    if args.baseline:
        baseline(result, cfg, args.repeats)
    if args.threads:
        threads(result, cfg, args.repeats, args.busy)
    return 0


if __name__ == "__main__":
    sys.exit(main())
