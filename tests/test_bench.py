"""ljump bench: timing statistics, rows and goals, the table and bench.json, the paper-method
baseline's physics (against the pipeline's own re-simulation), and the --quick command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ljump.bench.cases import GOALS, Row, skipped
from ljump.bench.harness import BenchReport, BenchSettings
from ljump.bench.report import fmt_value, format_table, report_dict, write_report
from ljump.bench.timing import Stats, repeat


def test_stats_median_min_max_ignore_non_finite() -> None:
    st = Stats.of([3.0, 1.0, math.nan, 2.0, 10.0])
    assert (st.median, st.min, st.max, st.n) == (2.5, 1.0, 10.0, 4)
    empty = Stats.of([math.nan])
    assert empty.n == 0 and math.isnan(empty.median)
    ms = st.scaled(1e3, "ms")
    assert ms.median == 2500.0 and ms.unit == "ms"


def test_repeat_times_every_call_and_keeps_values() -> None:
    calls: list[int] = []

    def work() -> int:
        calls.append(1)
        sum(range(20000))
        return len(calls)

    sample = repeat(work, 4)
    assert sample.values == (1, 2, 3, 4) and sample.last == 4
    assert len(sample.times) == 4 and all(t > 0 for t in sample.times)
    assert len(sample.cpu_times) == 4 and sample.cpu.n == 4
    with pytest.raises(ValueError):
        repeat(work, 0)


def test_goal_met_follows_the_sense_of_the_goal() -> None:
    fast = Row("thrust_cold.collocation", "t", Stats(0.1, 0.1, 0.1, 5))
    slow = Row("thrust_cold.collocation", "t", Stats(0.2, 0.1, 0.3, 5))
    assert fast.goal_met is True and slow.goal_met is False
    ratio_hi = Row("baseline_ratio", "r", Stats(40.0, 40.0, 40.0, 1, "x"))
    ratio_lo = Row("baseline_ratio", "r", Stats(20.0, 20.0, 20.0, 1, "x"))
    assert ratio_hi.goal_met is True and ratio_lo.goal_met is False
    assert Row("gait", "g", Stats(1.0, 1.0, 1.0, 1)).goal_met is None
    assert skipped("thrust_warm", "w", "why").goal_met is None
    assert GOALS["thrust_warm"][0] == 0.030


def _report() -> BenchReport:
    rows = (Row("thrust_cold.collocation", "thrust NLP cold solve", Stats(0.2, 0.19, 0.25, 5),
                {"iterations": [16] * 5}, "16 it", Stats(0.18, 0.17, 0.2, 5)),
            Row("baseline_ratio", "baseline / ljump", Stats(12.0, 12.0, 12.0, 1, "x")),
            Row("controller_tick_median", "tick", Stats(0.7, 0.5, 3.0, 100, "ms")),
            skipped("optimize_process", "process", "--quick"),
            Row("codegen_compile.collocation", "code generation", None, {"nan": math.nan},
                "all from cache"))
    return BenchReport(rows, BenchSettings.quick_settings(), {"cores": 2, "loadavg": [1.0]},
                       12.0)


def test_table_shows_values_goals_and_skips() -> None:
    text = format_table(_report())
    lines = text.splitlines()
    assert lines[1].split()[:5] == ["row", "median", "min", "max", "n"]
    cold = next(line for line in lines if line.startswith("thrust NLP cold solve"))
    assert "200.0 ms" in cold and "190.0 ms" in cold and "MISS" in cold and "16 it" in cold
    assert "180.0 ms" in cold  # CPU median column
    tick = next(line for line in lines if line.startswith("tick"))
    assert "0.700 ms" in tick and " ok" in tick
    assert "skipped: --quick" in text
    assert fmt_value(2.5, "s") == "2.50 s" and fmt_value(math.nan, "s") == "-"


def test_bench_json_is_strict_json_with_every_row(tmp_path: Path) -> None:
    path = write_report(_report(), tmp_path)
    data = json.loads(path.read_text())  # NaN would have made write_json fail
    keys = [r["key"] for r in data["rows"]]
    assert keys == ["thrust_cold.collocation", "baseline_ratio", "controller_tick_median",
                    "optimize_process", "codegen_compile.collocation"]
    cold = data["rows"][0]
    assert cold["median"] == 0.2 and cold["n"] == 5 and cold["goal_met"] is False
    assert cold["goal"] == {"bound": 0.15, "sense": "max", "unit": "s"}
    assert cold["cpu"]["median"] == 0.18
    assert data["rows"][3]["median"] is None and data["rows"][3]["note"].startswith("skipped")
    assert data["rows"][4]["detail"]["nan"] is None
    assert data["settings"]["quick"] is True
    assert report_dict(_report())["machine"]["cores"] == 2


@pytest.fixture(scope="module")
def thrust_setup() -> tuple[object, object, object]:
    from ljump.config import load_config
    from ljump.gait.running import solve_gait
    from ljump.jump.pipeline import thrust_spec

    config = load_config(None, [])
    gait = solve_gait(6.0, config.gait, config.model)
    return config, gait, thrust_spec(gait, config)


def test_baseline_shooting_matches_the_pipeline_resimulation(thrust_setup) -> None:
    """The baseline's single-shooting evaluation is the same physics as the pipeline's
    re-simulation: same span estimate, peaks and liftoff values for the same parameters, from
    two integrators (the baseline's DOP853, the pipeline's Radau)."""
    from ljump.bench.baseline import ThrustShooting
    from ljump.jump.simulate import simulate_step
    from ljump.templates.flight import time_to_height

    config, gait, spec = thrust_setup
    shoot = ThrustShooting(spec, config, float(gait.touchdown_span), rtol=1e-10, atol=1e-12)
    params = spec.guess.as_array()
    point = shoot.evaluate(params)
    assert point.ok and shoot.simulations == 1
    assert shoot.evaluate(params.copy()) is point and shoot.simulations == 1  # cached
    sim = simulate_step("long_jump", spec.start_position, spec.start_velocity, spec.guess,
                        spec.p_hip, config.model, leg_twist=spec.leg_twist,
                        m2_touchdown_velocity=spec.m2_touchdown_velocity)
    lo_p, lo_v = sim.liftoff_position, sim.liftoff_velocity
    t_fl = time_to_height(lo_p[2], lo_v[2], float(gait.touchdown_height), config.model.g)
    span = float(lo_p[0] - sim.foot_position[0] + lo_v[0] * t_fl + gait.touchdown_span)
    assert point.span == pytest.approx(span, rel=1e-7)
    assert point.stance_time == pytest.approx(sim.stance_time, rel=1e-7)
    assert point.liftoff_lateral_velocity == pytest.approx(lo_v[1], abs=1e-7)
    assert point.liftoff_leg_length == pytest.approx(sim.liftoff_leg_length, rel=1e-7)
    # the dense peak is at least the peak over the solver's steps, and close to it
    assert point.peak_grf >= sim.peak_vertical_grf_spring - 1e-6
    assert point.peak_grf == pytest.approx(sim.peak_vertical_grf_spring, rel=2e-2)
    assert point.min_com_height <= sim.min_com_height + 1e-9
    ineq, eq = shoot.constraints(point)
    assert ineq.shape == (4,) and eq.shape == (1,)
    assert ineq[0] == pytest.approx((4000.0 - point.peak_grf) / 1e3)


def test_baseline_failed_simulation_is_a_penalized_point(thrust_setup) -> None:
    from ljump.bench.baseline import ThrustShooting

    config, gait, spec = thrust_setup
    shoot = ThrustShooting(spec, config, float(gait.touchdown_span), rtol=1e-6, atol=1e-8)
    # a leg so short and flat that the CoM can never come down to touchdown
    bad = shoot.evaluate(np.array([0.0, 0.0, 0.1, 2e4, 0.0]))
    assert not bad.ok
    assert shoot.max_violation(bad) > 1.0


@pytest.mark.slow
def test_bench_quick_command_writes_all_rows(tmp_path: Path) -> None:
    """``ljump bench --quick --out DIR``: exit 0, the table, and bench.json with every row of
    the issue (measured or skipped with a reason, never silently missing)."""
    from ljump.cli import main

    assert main(["bench", "--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    rows = {r["key"]: r for r in data["rows"]}
    required = ["import", "codegen_compile.collocation", "thrust_cold_codegen.collocation",
                "gait", "thrust_build.collocation", "thrust_solver_build.collocation", "thrust_cold.collocation",
                "landing_cold.collocation", "full_optimize.collocation",
                "full_optimize_solving.collocation", "thrust_warm", "baseline",
                "baseline_ratio", "optimize_process", "sweep.1", "sweep.2",
                "controller_tick_median", "controller_tick_p95", "sim_realtime_factor"]
    assert [k for k in required if k not in rows] == []
    assert data["errors"] == {}
    for key in ("thrust_cold.collocation", "landing_cold.collocation", "thrust_warm",
                "full_optimize.collocation", "baseline", "controller_tick_median"):
        assert rows[key]["n"] >= 1 and rows[key]["median"] > 0, key
    assert rows["thrust_cold.collocation"]["detail"]["status"] == "Solve_Succeeded"
    assert rows["sweep.1"]["detail"]["failed"] == 0 and rows["sweep.2"]["detail"]["failed"] == 0
    # the warm start must pay off against the cold solve at the same speed
    warm = rows["thrust_warm"]["detail"]
    assert max(warm["iterations"]) < warm["cold_iterations"]
    assert abs(warm["span_warm"] - warm["span_cold"]) < 1e-6 * abs(warm["span_cold"])


def test_bench_rejects_bad_repeats(capsys: pytest.CaptureFixture[str]) -> None:
    from ljump.cli import main

    assert main(["bench", "--repeats", "0"]) == 2
    assert "--repeats=0" in capsys.readouterr().err


def test_codegen_compiles_once_then_loads_from_the_cache(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """A compiled Function gives the same numbers as CasADi's VM; the second request for the
    same Function is a cache hit (no compiler run), a different Function compiles anew."""
    import casadi as ca

    from ljump.bench import codegen

    if codegen.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("LJUMP_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 3)
    fn = ca.Function("tiny", [x], [ca.vertcat(ca.sin(x[0]) * x[1], x[2] ** 3), ca.jacobian(
        ca.sin(x[0]) * x[1], x)])
    before = codegen.STATS.as_dict()
    ext = codegen.compiled(fn)
    mid = codegen.STATS.as_dict()
    assert mid["compiled"] == before["compiled"] + 1
    assert ext.is_a("External") or ext.class_name() != fn.class_name()
    value = np.array([0.3, -1.2, 2.0])
    for a, b in zip(fn(value), ext(value)):
        np.testing.assert_allclose(np.array(a), np.array(b), rtol=1e-14, atol=1e-15)
    again = codegen.compiled(fn)
    after = codegen.STATS.as_dict()
    assert after["compiled"] == mid["compiled"] and after["cached"] == mid["cached"] + 1
    np.testing.assert_allclose(np.array(again(value)[0]), np.array(fn(value)[0]), rtol=1e-14)
    other = ca.Function("tiny", [x], [x * 2, x])
    assert codegen.function_key(other, "gcc") != codegen.function_key(fn, "gcc")
    assert len(list((tmp_path / "codegen").glob("tiny_*.so"))) == 1


def test_codegen_without_compiler_returns_the_function(monkeypatch: pytest.MonkeyPatch) -> None:
    import casadi as ca

    from ljump.bench import codegen

    monkeypatch.setattr(codegen, "compiler", lambda: None)
    x = ca.SX.sym("x")
    fn = ca.Function("f", [x], [x * x])
    assert codegen.compiled(fn) is fn


@pytest.mark.slow
def test_solver_codegen_switch_gives_the_same_optimum(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """``solver.codegen=true`` compiles the per-call derivatives (into a fresh cache here) and
    reaches the same thrust and landing optima as CasADi's virtual machine."""
    from ljump.bench import codegen
    from ljump.config import load_config
    from ljump.gait.running import solve_gait
    from ljump.jump.pipeline import optimize_jump

    if codegen.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("LJUMP_CACHE", str(tmp_path))
    plain = load_config(None, [])
    gait = solve_gait(6.0, plain.gait, plain.model)
    before = codegen.STATS.compiled
    fast = optimize_jump(6.0, load_config(None, ["solver.codegen=true"]), gait=gait)
    assert codegen.STATS.compiled > before
    assert fast.thrust.nlp.stats["structured"] == ("jacobian", "hessian")
    ref = optimize_jump(6.0, plain, gait=gait)
    assert fast.thrust.objective == pytest.approx(ref.thrust.objective, rel=1e-9)
    assert fast.landing.objective == pytest.approx(ref.landing.objective, rel=1e-7, abs=1e-9)
    assert fast.span["total"] == pytest.approx(ref.span["total"], rel=1e-9)
