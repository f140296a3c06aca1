"""Run every bench row in one process, in a fixed order, and collect a :class:`BenchReport`."""

from __future__ import annotations

import math
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ljump.bench.cases import Row, skipped

TRANSCRIPTIONS = ("collocation", "multiple_shooting")


@dataclass(frozen=True)
class BenchSettings:
    """What to run.

    repeats: repeats of each in-process timing (the issue asks for >= 5); quick: the smoke run
    of ``--quick`` (default transcription only, 2 repeats, a one-iteration baseline, one case
    per sweep worker, a short simulation); speed / warm_speed: approach speeds [m/s] of the cold and
    warm-started solves; sweep_speeds: speeds of the throughput sweeps; sim_duration: simulated
    seconds of the controller row [s]; process_repeats: runs of ``ljump optimize`` as a child.
    """

    repeats: int = 5
    quick: bool = False
    speed: float = 6.0
    warm_speed: float = 6.1
    transcriptions: tuple[str, ...] = TRANSCRIPTIONS
    sweep_speeds: tuple[float, ...] = (5.8, 5.9, 6.0, 6.1)
    sim_duration: float = 2.0
    process_repeats: int = 3
    baseline_repeats: int = 5

    @classmethod
    def quick_settings(cls) -> "BenchSettings":
        return cls(repeats=2, quick=True, transcriptions=("collocation",),
                   sweep_speeds=(6.0, 6.1), sim_duration=0.5, process_repeats=0,
                   baseline_repeats=1)


@dataclass(frozen=True)
class BenchReport:
    """All rows plus where and how they were measured."""

    rows: tuple[Row, ...]
    settings: BenchSettings
    machine: dict[str, Any]
    elapsed: float
    errors: dict[str, str] = field(default_factory=dict)

    def row(self, key: str) -> Row:
        for r in self.rows:
            if r.key == key:
                return r
        raise KeyError(key)


def machine_info() -> dict[str, Any]:
    """CPU count, load, library versions: the context of every number."""
    import casadi
    import numpy
    import scipy

    try:
        load = list(os.getloadavg())
    except OSError:  # pragma: no cover - not Linux
        load = []
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        cores = os.cpu_count() or 0
    return {"cores": cores, "loadavg": load, "python": platform.python_version(),
            "platform": platform.platform(), "casadi": casadi.__version__,
            "numpy": numpy.__version__, "scipy": scipy.__version__,
            "omp_num_threads": os.environ.get("OMP_NUM_THREADS")}


def run_bench(config: Any, settings: BenchSettings,
              progress: Callable[[str], None] | None = None) -> BenchReport:
    """Measure every row (see :mod:`ljump.bench.cases`). A row whose measurement raises is
    recorded as skipped with the error, so one failure does not lose the rest."""
    from ljump.bench import cases

    start = time.perf_counter()
    say = progress or (lambda _msg: None)
    rows: list[Row] = []
    errors: dict[str, str] = {}
    s = settings
    default = config.transcription.method

    def attempt(key: str, label: str, fn: Callable[[], list[Row]]) -> list[Row]:
        say(label)
        try:
            out = fn()
        except Exception as exc:  # a broken row must not hide the others; say what broke
            message = " ".join(f"{type(exc).__name__}: {exc}".split())[:300]
            errors[key] = message
            out = [skipped(key, label, message)]
        rows.extend(out)
        return out

    attempt("import", "import cost", lambda: cases.import_cost(1 if s.quick else 3))
    holder: dict[str, Any] = {}

    def gait_rows() -> list[Row]:
        out, holder["gait"] = cases.gait_solve(config, s.speed, s.repeats)
        return out

    attempt("gait", "gait solve", gait_rows)
    if "gait" not in holder:
        return BenchReport(tuple(rows), s, machine_info(), time.perf_counter() - start, errors)
    gait = holder["gait"]

    for method in s.transcriptions:
        def steps(method: str = method) -> list[Row]:
            timings = cases.step_solves(config, gait, method, s.repeats)
            holder[f"thrust.{method}"] = timings.thrust_solution
            return list(timings.rows)

        attempt(f"thrust_cold.{method}", f"thrust/landing solves [{method}]", steps)

        def full(method: str = method) -> list[Row]:
            out, holder[f"result.{method}"] = cases.full_optimize(
                config, s.speed, method, 1 if s.quick else s.repeats)
            return out

        attempt(f"full_optimize.{method}", f"full optimize [{method}]", full)

    attempt(f"codegen_compile.{default}", "code generation", lambda: cases.codegen(
        config, gait, default, s.repeats, cold_cache=not s.quick))

    if f"thrust.{default}" in holder:
        attempt("thrust_warm", "warm re-solve", lambda: cases.warm_resolve(
            config, default, s.speed, s.warm_speed, holder[f"thrust.{default}"], s.repeats))
    else:
        rows.append(skipped("thrust_warm", "thrust warm re-solve", "no cold solution"))

    result = holder.get(f"result.{default}")
    cold = next((r for r in rows if r.key == f"thrust_cold.{default}"), None)
    if result is not None:
        reference = float(result.span["thrust_estimate"])
        attempt("baseline", "paper-method baseline", lambda: cases.baseline(
            config, gait, reference, cold, s.baseline_repeats, max_iter=1 if s.quick else 100))
    else:
        rows.append(skipped("baseline", "paper-method baseline", "no ljump optimum"))

    if s.process_repeats > 0:
        attempt("optimize_process", "ljump optimize process",
                lambda: cases.optimize_process(s.speed, s.process_repeats))
    else:
        rows.append(skipped("optimize_process", "'ljump optimize' as a process", "--quick"))

    stages = "thrust" if s.quick else "full"
    for workers in (1, 2):
        # --quick: one case per worker, enough to see that both paths work
        speeds = list(s.sweep_speeds[:workers] if s.quick else s.sweep_speeds)
        attempt(f"sweep.{workers}", f"sweep, {workers} worker(s)",
                lambda w=workers, v=speeds: [cases.sweep_throughput(v, w, stages)])

    attempt("controller_tick_median", "controller and simulation",
            lambda: cases.controller(s.sim_duration))
    return BenchReport(tuple(rows), s, machine_info(), time.perf_counter() - start, errors)

