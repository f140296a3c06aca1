"""What each row of ``ljump bench`` measures.

Every function returns :class:`Row` objects. Times are wall-clock [s] measured in this process
(except the rows that time a child process on purpose: import cost, ``ljump optimize`` as a
whole, sweep workers). "Cold" means from the problem's own initial guess (the forward
simulation of Table IV's parameters) with the IPOPT solver object already built; building it
is reported separately as a one-time cost.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ljump.bench.timing import Stats, repeat, timed

#: the issue's goals on this 2-core machine: row key -> (bound, 'max' | 'min', unit).
GOALS: dict[str, tuple[float, str, str]] = {
    "thrust_cold.collocation": (0.150, "max", "s"),
    "thrust_warm": (0.030, "max", "s"),
    "full_optimize_solving.collocation": (0.5, "max", "s"),
    "optimize_process": (5.0, "max", "s"),
    "baseline_ratio": (30.0, "min", "x"),
    "controller_tick_median": (1.0, "max", "ms"),
    "sim_realtime_factor": (1.0, "min", "x"),
}


@dataclass(frozen=True)
class Row:
    """One line of the bench table.

    key: stable identifier (``bench.json``); label: table text; stats: the measurement
    (None when skipped); detail: extra numbers (iterations, spans, IPOPT-only times ...);
    note: one line of context, e.g. why a row was skipped.
    """

    key: str
    label: str
    stats: Stats | None
    detail: dict[str, Any] = field(default_factory=dict)
    note: str = ""
    cpu: Stats | None = None  # process CPU time of the same repeats (in-process rows)

    @property
    def goal(self) -> tuple[float, str, str] | None:
        return GOALS.get(self.key)

    @property
    def goal_met(self) -> bool | None:
        """Whether the median meets the issue's goal (None: no goal or no measurement)."""
        if self.goal is None or self.stats is None or not math.isfinite(self.stats.median):
            return None
        bound, sense, _unit = self.goal
        return self.stats.median <= bound if sense == "max" else self.stats.median >= bound


def skipped(key: str, label: str, why: str) -> Row:
    """A row that was not measured, with the reason."""
    return Row(key, label, None, note=f"skipped: {why}")


# -- NLP solves -------------------------------------------------------------------------------
@dataclass(frozen=True)
class StepTimings:
    """Rows of one transcription plus the objects later rows reuse."""

    rows: tuple[Row, ...]
    thrust_solution: Any
    thrust_problem: Any


def _solve_rows(step: str, method: str, problem: Any, build: float, repeats: int
                ) -> tuple[list[Row], Any]:
    """Build, first solve (creates the IPOPT solver) and ``repeats`` cold solves of a step."""
    first, first_wall = timed(problem.solve)
    solver_build = float(first.nlp.stats.get("build_time", math.nan))
    sample = repeat(problem.solve, repeats)
    sols = sample.values
    ipopt = Stats.of([s.solve_time for s in sols])
    detail = {"iterations": [int(s.iterations) for s in sols],
              "status": sols[-1].status,
              "objective": float(sols[-1].objective),
              "ipopt_time": ipopt.__dict__,
              "n_variables": int(first.nlp.stats.get("n_variables", 0)),
              "n_constraints": int(first.nlp.stats.get("n_constraints", 0)),
              "structured": list(first.nlp.stats.get("structured", ()))}
    rows = [
        Row(f"{step}_build.{method}", f"{step} problem build [{method}]",
            Stats.of([build]), {"what": "StepProblem(...) incl. guess simulation and terms"}),
        Row(f"{step}_solver_build.{method}", f"{step} IPOPT solver creation [{method}]",
            Stats.of([solver_build]), {"first_solve_wall": first_wall}),
        Row(f"{step}_cold.{method}", f"{step} NLP cold solve [{method}]", sample.stats, detail,
            note=f"{sols[-1].iterations} it, IPOPT {ipopt.median * 1e3:.0f} ms",
            cpu=sample.cpu),
    ]
    return rows, sols[-1]


def step_solves(config: Any, gait: Any, method: str, repeats: int) -> StepTimings:
    """Thrust and landing cold solves for one transcription (the landing starts at the apex
    after the re-simulated thrust optimum, as in :func:`ljump.jump.pipeline.optimize_jump`)."""
    from ljump.jump.pipeline import (apex_after, build_landing, build_thrust, check_solution,
                                     make_transcription, resimulate)

    tr = make_transcription(config.transcription, method)
    thrust_problem, t_build = timed(lambda: build_thrust(gait, config, tr))
    rows, thrust = _solve_rows("thrust", method, thrust_problem, t_build, repeats)
    check_solution(thrust)
    sim, resim_time = timed(lambda: resimulate(thrust, thrust_problem.spec, config.model))
    rows[-1].detail["resimulate_time"] = resim_time  # the adaptive check every optimum gets
    apex_p, apex_v = apex_after(sim, config.model.g)
    landing_problem, l_build = timed(lambda: build_landing(apex_p, apex_v, gait, config, tr))
    landing_rows, _ = _solve_rows("landing", method, landing_problem, l_build, repeats)
    return StepTimings(tuple(rows + landing_rows), thrust, thrust_problem)


def full_optimize(config: Any, speed: float, method: str, repeats: int) -> tuple[list[Row], Any]:
    """``optimize_jump`` end to end (gait, thrust, landing, both re-simulations), repeated."""
    from ljump.jump.pipeline import optimize_jump

    sample = repeat(lambda: optimize_jump(speed, config, transcription=method), repeats)
    results = sample.values
    solving = [r.thrust.solve_time + r.landing.solve_time for r in results]
    last = results[-1]
    detail = {"span_total": float(last.span["total"]),
              "span_thrust_estimate": float(last.span["thrust_estimate"]),
              "tof_error": float(last.tof_error),
              "stage_times": {k: float(v) for k, v in last.timings.items()}}
    rows = [Row(f"full_optimize.{method}", f"full optimize: gait+thrust+landing [{method}]",
                sample.stats, detail, note=f"span {last.span['total']:.4f} m", cpu=sample.cpu),
            Row(f"full_optimize_solving.{method}", f"  of which IPOPT solving [{method}]",
                Stats.of(solving), {"what": "thrust + landing t_wall_total"})]
    return rows, last


def warm_resolve(config: Any, method: str, speed_from: float, speed_to: float,
                 warm_from: Any, repeats: int) -> list[Row]:
    """Thrust re-solve at ``speed_to`` [m/s] started from the ``speed_from`` solution.

    A new thrust problem is built at ``speed_to`` (its gait, TOF state, touchdown span and
    height) and solved with IPOPT's warm start from ``warm_from`` (a StepSolution of the
    same transcription); one cold solve at ``speed_to`` is reported beside it.
    """
    from ljump.gait.running import solve_gait
    from ljump.jump.pipeline import build_thrust, make_transcription

    gait = solve_gait(speed_to, config.gait, config.model)
    problem = build_thrust(gait, config, make_transcription(config.transcription, method))
    problem.solve(warm_start=warm_from)  # builds the warm-start solver (a one-time cost)
    sample = repeat(lambda: problem.solve(warm_start=warm_from), repeats)
    sols = sample.values
    cold = problem.solve()
    detail = {"iterations": [int(s.iterations) for s in sols], "status": sols[-1].status,
              "ipopt_time": Stats.of([s.solve_time for s in sols]).__dict__,
              "span_warm": float(sols[-1].objective), "span_cold": float(cold.objective),
              "cold_iterations": int(cold.iterations), "cold_ipopt_time": float(cold.solve_time)}
    return [Row("thrust_warm", f"thrust warm re-solve {speed_from:g} -> {speed_to:g} m/s "
                f"[{method}]", sample.stats, detail,
                note=f"{sols[-1].iterations} it (cold at {speed_to:g}: {cold.iterations} it)",
                cpu=sample.cpu)]


# -- the paper's method -----------------------------------------------------------------------
def baseline(config: Any, gait: Any, reference_span: float, ljump_cold: Row | None,
             repeats: int, max_iter: int = 100) -> list[Row]:
    """Single shooting + SLSQP (:mod:`ljump.bench.baseline`) on the thrust step, and the ratio
    of its time to ljump's thrust cold solve row ``ljump_cold`` (same problem, same guess)."""
    from ljump.bench.baseline import BASELINE_METHOD, solve_thrust_single_shooting
    from ljump.jump.pipeline import thrust_spec

    spec = thrust_spec(gait, config)
    sample = repeat(lambda: solve_thrust_single_shooting(
        spec, config, float(gait.touchdown_span), reference_span=reference_span,
        max_iter=max_iter), repeats)
    res = sample.values[-1]
    to_acc = Stats.of([r.time_to_accuracy for r in sample.values])
    rel = abs(res.span - reference_span) / abs(reference_span)
    detail = {"integrator": BASELINE_METHOD, "iterations": res.iterations, "simulations": res.simulations,
              "success": res.success, "message": res.message, "span": res.span,
              "reference_span": reference_span, "span_rel_diff": rel,
              "max_violation": res.max_violation,
              "time_to_accuracy": to_acc.__dict__,
              "parameters": [float(v) for v in res.parameters]}
    truncated = max_iter < 100
    rows = [Row("baseline", "paper method: single shooting + SLSQP (FD)", sample.stats, detail,
                note=(f"{res.iterations} it, {res.simulations} sims, span diff {rel:.1e}"
                      + ("; truncated (--quick)" if truncated else "")), cpu=sample.cpu)]
    cold = None if ljump_cold is None else ljump_cold.stats
    if truncated or cold is None or not math.isfinite(cold.median):
        rows.append(skipped("baseline_ratio", "baseline / ljump thrust cold",
                            "needs the converged baseline (not in --quick)"))
        return rows
    ratio = sample.stats.median / cold.median
    ratio_acc = to_acc.median / cold.median if to_acc.n else math.nan
    cpu_ratio = (sample.cpu.median / ljump_cold.cpu.median
                 if ljump_cold is not None and ljump_cold.cpu is not None else math.nan)
    # ljump's optimum is only checked once re-simulated; the baseline's points already are
    resim = float(ljump_cold.detail.get("resimulate_time", math.nan)) if ljump_cold else math.nan
    ratio_resim = sample.stats.median / (cold.median + resim)
    rows.append(Row("baseline_ratio", "baseline / ljump thrust cold (wall medians)",
                    Stats(ratio, ratio, ratio, 1, "x"),
                    {"cpu_ratio": cpu_ratio, "with_resimulation_ratio": ratio_resim,
                     "to_accuracy_ratio": ratio_acc,
                     "to_accuracy": "baseline's first iterate within 0.1% of the reference "
                                    "span with every constraint within 5e-3 (kN, m, m/s)"},
                    note=(f"CPU {cpu_ratio:.1f}x; incl. ljump's re-simulation "
                          f"{ratio_resim:.1f}x; baseline stopped at 0.1% span "
                          f"{ratio_acc:.1f}x")))
    return rows


# -- one-time costs ---------------------------------------------------------------------------
def import_cost(repeats: int) -> list[Row]:
    """Time to import the optimizer stack in a fresh interpreter (child processes)."""
    code = ("import time; t = time.perf_counter(); import ljump.jump.pipeline, "
            "ljump.transcription.collocation, casadi; print(time.perf_counter() - t)")
    times = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True, cwd=_repo_root(),
                             env=child_env())
        times.append(float(out.stdout.strip().splitlines()[-1]))
    return [Row("import", "import ljump + casadi (fresh process)", Stats.of(times))]


def codegen(config: Any, gait: Any, method: str, repeats: int, cold_cache: bool) -> list[Row]:
    """Compiled per-call derivative Functions (:mod:`ljump.bench.codegen`) vs CasADi's VM.

    Builds the thrust problem twice: without the hook (VM), and with
    ``NlpProblem.derivative_hook = codegen.compiled``. ``cold_cache``: compile into an empty
    temporary cache (the cost a clean checkout pays once per model/mesh/speed); otherwise the
    persistent cache is used. Reports compile time, cached load time and both solve times.
    """
    from ljump.bench import codegen as cg
    from ljump.jump.pipeline import build_thrust, make_transcription

    tr = make_transcription(config.transcription, method)
    vm_problem = build_thrust(gait, config, tr)
    vm_problem.solve()
    vm = repeat(vm_problem.solve, repeats)
    saved = os.environ.get("LJUMP_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        if cold_cache:
            os.environ["LJUMP_CACHE"] = tmp
        try:
            before = cg.STATS.as_dict()
            problem = build_thrust(gait, config, tr)
            problem.nlp.derivative_hook = cg.compiled
            first, first_wall = timed(problem.solve)
            mid = cg.STATS.as_dict()
            again = build_thrust(gait, config, tr)  # same Functions: all from the cache now
            again.nlp.derivative_hook = cg.compiled
            again.solve()
            after = cg.STATS.as_dict()
            fast = repeat(problem.solve, repeats)
        finally:
            if saved is None:
                os.environ.pop("LJUMP_CACHE", None)
            else:
                os.environ["LJUMP_CACHE"] = saved
    compiled_n = mid["compiled"] - before["compiled"]
    compile_time = mid["compile_time"] - before["compile_time"]
    failures = mid["failures"][len(before["failures"]):]
    speedup = vm.stats.median / fast.stats.median
    same = abs(fast.last.objective - vm.last.objective) <= 1e-9 * abs(vm.last.objective)
    detail = {"compiled": compiled_n, "compile_time": compile_time,
              "cached_loads": after["cached"] - mid["cached"],
              "cached_load_time": after["load_time"] - mid["load_time"],
              "first_solve_wall": first_wall, "failures": failures,
              "cache": "cold (temporary)" if cold_cache else str(cg.cache_dir()),
              "vm_solve": vm.stats.__dict__, "speedup": speedup, "same_optimum": same,
              "used_by_default": False}
    return [
        Row(f"codegen_compile.{method}", f"code generation: compile local derivatives "
            f"[{method}]", Stats.of([compile_time]) if compiled_n else None, detail,
            note=(f"{compiled_n} Functions, gcc {' '.join(cg.CFLAGS[:1])}; cached load "
                  f"{1e3 * detail['cached_load_time']:.1f} ms; opt-in (not default)"
                  if compiled_n else "all from cache" if not failures else
                  f"failed: {failures[0]}")),
        Row(f"thrust_cold_codegen.{method}", f"thrust NLP cold solve, compiled derivatives "
            f"[{method}]", fast.stats, {"iterations": [int(s.iterations) for s in fast.values],
                                        "same_optimum": same},
            note=f"{speedup:.2f}x vs VM ({vm.stats.median * 1e3:.0f} ms)", cpu=fast.cpu),
    ]


def gait_solve(config: Any, speed: float, repeats: int) -> tuple[list[Row], Any]:
    """The steady gait (NLP + adaptive polish) at ``speed``."""
    from ljump.gait.running import solve_gait

    sample = repeat(lambda: solve_gait(speed, config.gait, config.model), repeats)
    return [Row("gait", f"gait solve at {speed:g} m/s", sample.stats, cpu=sample.cpu)], \
        sample.last


def optimize_process(speed: float, repeats: int) -> list[Row]:
    """``ljump optimize --speed S --out TMP`` as a whole child process (imports, figures)."""
    times = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "ljump.cli", "optimize", "--speed", str(speed),
                            "--out", tmp], capture_output=True, check=True, cwd=_repo_root(),
                           env=child_env())
            times.append(time.perf_counter() - start)
    return [Row("optimize_process", f"'ljump optimize --speed {speed:g} --out DIR' process",
                Stats.of(times), {"includes": "interpreter start, imports, gait, both NLPs, "
                                              "re-simulation, plan, 3 figures, JSON"})]


# -- sweeps -----------------------------------------------------------------------------------
def sweep_throughput(speeds: list[float], workers: int, stages: str = "full") -> Row:
    """Cases per minute of ``ljump.studies.run_sweep`` over ``speeds`` with ``workers``
    local worker processes (cold cases; worker start-up included, as a user sees it)."""
    from ljump.studies.runner import run_sweep
    from ljump.studies.sweep import parse_sweep

    spec = parse_sweep({"name": "bench", "sweep": {"mode": "zip", "values": {"speed": speeds}},
                        "stages": stages, "chain": 1})
    with tempfile.TemporaryDirectory() as tmp:
        report = run_sweep(spec, Path(tmp) / "sweep", workers=workers, progress=False)
    rate = 60.0 * report.ran / report.elapsed if report.elapsed > 0 else math.nan
    return Row(f"sweep.{workers}", f"sweep throughput, {workers} worker(s), stages={stages}",
               Stats(rate, rate, rate, 1, "cases/min"),
               {"cases": report.ran, "failed": report.failed, "elapsed": report.elapsed},
               note=f"{report.ran} cases in {report.elapsed:.1f} s ({report.failed} failed)")


# -- controller and simulation ----------------------------------------------------------------
def controller(duration: float, scenario: str = "stand") -> list[Row]:
    """Controller tick (median, p95) and simulation real-time factor of one scenario run."""
    from ljump.control.proxqp_backend import loaded_build
    from ljump.sim.runner import run_scenario

    result, _ = run_scenario(scenario, duration=duration)
    ticks = [float(t) for t in result.tick_ms]
    stats = result.tick_stats_ms()
    tick = Stats.of(ticks, "ms")
    detail = {"ticks": len(ticks), "p95": stats["p95"], "scenario": scenario,
              "sim_time": result.sim_time, "fell": bool(result.fell), "proxsuite_build": loaded_build()}
    rtf = float(result.realtime_factor)
    return [Row("controller_tick_median", f"controller tick [{scenario}, {duration:g} s]",
                tick, detail, note=f"p95 {stats['p95']:.2f} ms"),
            Row("controller_tick_p95", "controller tick p95",
                Stats(stats["p95"], stats["p95"], stats["p95"], len(ticks), "ms")),
            Row("sim_realtime_factor", "simulation real-time factor (physics + controller)",
                Stats(rtf, rtf, rtf, 1, "x"), {"wall_time": result.wall_time})]


def _repo_root() -> str:
    """Directory that holds the ``ljump`` package (child processes import it from there)."""
    return str(Path(__file__).resolve().parents[2])


def child_env() -> dict[str, str]:
    """Environment for child processes: this interpreter's, with the package on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [_repo_root(), env.get("PYTHONPATH")]))
    return env
