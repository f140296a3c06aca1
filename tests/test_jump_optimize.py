"""The thrust and landing NLPs at 6 m/s (paper Section III): physics, accuracy, agreement.

One optimize per transcription is shared by the module (each takes a few seconds).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ljump.config import load_config
from ljump.jump.pipeline import JumpResult, apex_after, build_thrust, make_transcription, optimize_jump, solve_landing
from ljump.jump.report import result_dict


@pytest.fixture(scope="module")
def config():  # type: ignore[no-untyped-def]
    return load_config()


@pytest.fixture(scope="module")
def gait(config):  # type: ignore[no-untyped-def]
    from ljump.gait.running import solve_gait

    return solve_gait(6.0, config.gait, config.model)


@pytest.fixture(scope="module")
def result(config, gait) -> JumpResult:  # type: ignore[no-untyped-def]
    return optimize_jump(6.0, config, gait=gait)


def test_landing_returns_to_the_gait_tof(result: JumpResult) -> None:
    assert result.landing.success
    assert result.tof_error <= 1e-6


def test_landing_from_an_apex_reproduces_the_jump_and_adapts_to_another(config, gait, result: JumpResult) -> None:  # type: ignore[no-untyped-def]
    tr = make_transcription(config.transcription, result.transcription)
    apex_p, apex_v = apex_after(result.thrust_sim, config.model.g)
    sol, sim, seconds = solve_landing(apex_p, apex_v, gait, config, tr, warm_start=result)
    assert seconds > 0.0
    np.testing.assert_allclose(sol.parameters.as_array(), result.landing.parameters.as_array(), rtol=1e-5, atol=1e-6)
    # 0.3 m/s faster into the landing: a different step, still back to the gait's TOF
    faster, faster_sim, _ = solve_landing(apex_p, apex_v + np.array([0.3, 0.0, 0.0]), gait, config, tr, warm_start=result)
    final_p, final_v = apex_after(faster_sim, config.model.g)
    assert abs(final_p[2] - gait.tof_position[2]) < 1e-4 and abs(final_v[0] - gait.tof_velocity[0]) < 1e-4
    assert np.max(np.abs(faster.parameters.as_array() - sol.parameters.as_array())) > 1e-3


def test_landing_builds_from_a_low_apex_when_the_bounds_clip_the_guess(config, gait, result: JumpResult) -> None:  # type: ignore[no-untyped-def]
    """theta <= 0.06 rad clips the guess (the gait's 0.33 rad) to a near-vertical 0.97 m leg whose
    touchdown (~0.96 m) is above an apex at 0.95 m: the build used to fail on a NaN guess state
    (a scipy ValueError inside a humanoid run). Now l_td's guess is lowered and the step solves
    (least-squares return, as the humanoid's plan: no exact return to the gait from this apex)."""
    from ljump.api import update_config

    cfg = update_config(config, {"landing.bounds.theta": [0.0, 0.06], "landing.return_mode": "least_squares"})
    tr = make_transcription(cfg.transcription, result.transcription)
    apex_p, apex_v = apex_after(result.thrust_sim, config.model.g)
    low = np.array([apex_p[0], apex_p[1], 0.95])
    sol, sim, _ = solve_landing(low, apex_v, gait, cfg, tr)
    assert sol.parameters.theta <= 0.06 + 1e-6
    assert sim.touchdown_position[2] < 0.95


def test_a_flight_below_every_allowed_touchdown_is_infeasible_in_one_line(config, gait, result: JumpResult) -> None:  # type: ignore[no-untyped-def]
    from ljump.api import update_config
    from ljump.errors import InfeasibleError

    cfg = update_config(config, {"landing.bounds.l_td": [0.95, 0.97], "landing.bounds.theta": [0.0, 0.1]})
    tr = make_transcription(cfg.transcription, result.transcription)
    apex_p, apex_v = apex_after(result.thrust_sim, config.model.g)
    with pytest.raises(InfeasibleError, match=r"landing step: the flight's apex \(0\.800 m\) is below"):
        solve_landing(np.array([apex_p[0], apex_p[1], 0.8]), apex_v, gait, cfg, tr)


def test_thrust_constraints_active_as_in_the_paper(result: JumpResult) -> None:
    active = set(result.thrust.active)
    assert {"max_vertical_grf", "min_com_height", "liftoff_leg_length",
            "liftoff_lateral_velocity"} <= active
    # ... and their multipliers are not degenerate: each bound really limits the span
    for name in ("max_vertical_grf", "min_com_height", "liftoff_leg_length"):
        assert abs(result.sensitivities[name]) > 1e-5


def test_takeoff_angle_and_velocity_exchange(result: JumpResult) -> None:
    v_tof = np.asarray(result.gait.tof_velocity)
    v_lo = result.thrust_sim.liftoff_velocity
    angle = math.degrees(math.atan2(v_lo[2], math.hypot(v_lo[0], v_lo[1])))
    assert 20.0 <= angle <= 35.0
    # Fig. 6: forward speed is lost, vertical speed gained (the "pivot")
    assert v_lo[0] < v_tof[0] - 0.2
    assert v_lo[2] > 1.5
    assert abs(v_lo[1]) < 1e-6


def test_span_is_near_the_paper(result: JumpResult) -> None:
    """4.12 m in the paper; the TOF state differs (unpublished), so only 15% is asked."""
    assert abs(result.span["thrust_estimate"] - 4.12) / 4.12 < 0.15
    assert abs(result.span["total"] - 4.12) / 4.12 < 0.15
    parts = result.span["takeoff"] + result.span["flight"] + result.span["touchdown"]
    assert result.span["total"] == pytest.approx(parts)


def test_optimum_matches_adaptive_resimulation(result: JumpResult) -> None:
    """Defaults give a span error <= 0.1% and every constraint error <= 0.5%."""
    thrust = result.accuracy["thrust"].entries
    assert thrust["span_estimate"][2] <= 1e-3
    for step in ("thrust", "landing"):
        for name, (_, _, err) in result.accuracy[step].entries.items():
            assert err <= 5e-3, f"{step}.{name}: discretization error {err:.2e}"


def test_both_grf_peaks_reported_and_passive_peak_present(result: JumpResult) -> None:
    sim = result.thrust_sim
    assert sim.peak_vertical_grf_spring == pytest.approx(4000.0, rel=5e-3)
    # the passive foot-plant peak of Fig. 2 sits in the first ~20 ms, well above 4 kN
    early = sim.t < 0.02
    assert sim.grf[early, 2].max() > 1.3 * sim.grf[~early, 2].max()


def test_transcriptions_agree(config, gait, result: JumpResult) -> None:  # type: ignore[no-untyped-def]
    problem = build_thrust(gait, config, make_transcription(config.transcription,
                                                           "multiple_shooting"))
    ms = problem.solve()
    assert ms.success, ms.status
    col = result.thrust
    assert ms.terms["span"].value == pytest.approx(col.terms["span"].value, rel=2e-3)
    a, b = ms.parameters.as_array(), col.parameters.as_array()
    scale = np.array([1.0, 1.0, 1.0, 1e4, 0.1])  # rad, rad, m, N/m, m/rad: 1% of a typical size
    assert np.all(np.abs(a - b) / np.maximum(np.abs(b), 0.01 * scale) <= 0.01), (a, b)


@pytest.mark.parametrize(("name", "step"), [("liftoff_leg_length", 2e-3),
                                            ("min_com_height", 2e-3),
                                            ("max_vertical_grf", 10.0)])
def test_sensitivities_match_finite_difference_resolves(config, gait, result: JumpResult,
                                                        name: str, step: float) -> None:  # type: ignore[no-untyped-def]
    problem = build_thrust(gait, config, make_transcription(config.transcription))
    base = problem.solve(warm_start=result.thrust)
    term = base.terms[name]
    spans = []
    for sign in (1.0, -1.0):
        if math.isfinite(term.upper):
            problem.set_bounds(name, upper=term.upper + sign * step)
        else:
            problem.set_bounds(name, lower=term.lower + sign * step)
        sol = problem.solve(warm_start=base)
        assert sol.success
        spans.append(sol.terms["span"].value)
    fd = (spans[0] - spans[1]) / (2 * step)
    assert result.sensitivities[name] == pytest.approx(fd, rel=0.05)


def test_result_json_has_the_contract_keys(result: JumpResult) -> None:
    doc = result_dict(result)
    assert set(doc) >= {"speed", "model", "gait", "thrust", "landing", "span", "sensitivities",
                        "conventions"}
    assert set(doc["model"]) >= {"m1", "m2", "r2", "k2", "d2", "c2", "g"}
    assert set(doc["gait"]) >= {"tof_position", "tof_velocity", "theta", "phi", "l_td", "k_s",
                                "p_hip", "touchdown_height", "touchdown_span", "stance_time",
                                "flight_time"}
    step_keys = {"theta", "phi", "l_td", "k_s", "b_a", "p_hip", "tof_position", "tof_velocity",
                 "foot_position", "stance_time", "liftoff_position", "liftoff_velocity",
                 "takeoff_angle", "max_vertical_grf", "min_com_height", "liftoff_leg_length",
                 "touchdown_leg_length", "liftoff_lateral_velocity", "peak_vertical_grf_total",
                 "peak_vertical_grf_spring", "solver"}
    for step in ("thrust", "landing"):
        assert set(doc[step]) >= step_keys
        assert set(doc[step]["solver"]) >= {"status", "success", "iterations", "solve_time",
                                            "transcription"}
    assert set(doc["landing"]) >= {"final_tof_position", "final_tof_velocity", "tof_error"}
    assert set(doc["span"]) >= {"takeoff", "flight", "touchdown", "total", "thrust_estimate"}
    assert set(doc["conventions"]) >= {"grf_limit", "m2_touchdown_velocity", "leg_twist"}


def test_total_grf_reading_bounds_the_passive_peak(config, gait) -> None:  # type: ignore[no-untyped-def]
    """DESIGN section 5: bounding the total vertical GRF by 4 kN forces a steep leg and a much
    shorter jump than the spring reading."""
    from dataclasses import replace

    from ljump.jump.pipeline import resimulate

    cfg = replace(config, thrust=replace(config.thrust, grf_limit="total"))
    problem = build_thrust(gait, cfg, make_transcription(cfg.transcription))
    sol = problem.solve()
    assert sol.success, sol.status
    sim = resimulate(sol, problem.spec, cfg.model)
    assert sim.peak_vertical_grf_total <= 4000.0 * 1.005
    assert sol.terms["span"].value < 3.5


@pytest.fixture(scope="module")
def plan(result: JumpResult):  # type: ignore[no-untyped-def]
    from ljump.jump.plan import build_plan

    return build_plan(result, steps_before=2, steps_after=2)


def test_plan_is_one_continuous_trajectory(plan) -> None:  # type: ignore[no-untyped-def]
    dt = np.diff(plan.t)
    assert np.all(dt > 0)
    # position: no jumps beyond what the velocity explains; velocity: continuous at every
    # flight/stance switch (the touchdown map keeps the CoM velocity)
    step = np.linalg.norm(np.diff(plan.com_position, axis=0), axis=1)
    assert np.all(step <= 7.0 * dt + 1e-9)
    dv = np.linalg.norm(np.diff(plan.com_velocity, axis=0), axis=1)
    acc_bound = (np.linalg.norm(plan.com_acceleration, axis=1)[1:] + 1e3) * dt
    assert np.all(dv <= acc_bound)
    kinds = [s.kind for s in plan.segments]
    assert kinds[:2] == ["flight", "stance"] and kinds.count("stance") == 6


def test_plan_contacts_and_span(plan, result: JumpResult) -> None:  # type: ignore[no-untyped-def]
    feet = [c.foot for c in plan.contacts]
    assert all(a != b for a, b in zip(feet, feet[1:]))  # legs alternate
    steps = [c.step for c in plan.contacts]
    assert steps == ["run", "run", "thrust", "landing", "run", "run"]
    thrust, landing = plan.contacts[2], plan.contacts[3]
    assert landing.position[0] - thrust.position[0] == pytest.approx(result.span["total"], abs=1e-9)
    for c in plan.contacts:
        assert c.liftoff_time > c.touchdown_time
        ref = plan.at(0.5 * (c.touchdown_time + c.liftoff_time))
        assert ref["segment"].kind == "stance"
        assert np.allclose(ref["foot_position"], c.position)


def test_plan_of_thrust_and_landing_alone_simulates_no_gait_step(result: JumpResult, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Every humanoid re-solve builds this plan: the gait period that places the steps before
    the thrust is not needed then (two adaptive stance simulations saved); the plan starts at
    the thrust's TOF, unshifted."""
    import ljump.jump.simulate as simulate_module
    from ljump.jump.plan import build_plan

    def no_gait_step(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise AssertionError("build_plan simulated a gait step")

    monkeypatch.setattr(simulate_module, "simulate_step", no_gait_step)
    alone = build_plan(result, steps_before=0, steps_after=0)
    assert [c.step for c in alone.contacts] == ["thrust", "landing"]
    assert alone.meta["world_offset"] == [0.0, 0.0, 0.0]
    assert np.array_equal(alone.com_position[0], result.thrust_sim.start_position)


def test_plan_npz_round_trip(plan, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from ljump.jump.plan import JumpPlan

    plan.to_npz(tmp_path / "trajectory.npz")
    back = JumpPlan.from_npz(tmp_path / "trajectory.npz")
    assert np.array_equal(back.com_position, plan.com_position)
    assert back.contacts == plan.contacts and back.segments == plan.segments


def test_golden_metrics_at_6_m_s(result: JumpResult) -> None:
    """Regression guard on the default 6 m/s optimum (README table). A change here is either a
    bug or a deliberate modelling change that must update the README and this test together."""
    p = result.thrust.parameters
    assert math.degrees(p.theta) == pytest.approx(27.36, abs=0.1)
    assert math.degrees(p.phi) == pytest.approx(-11.66, abs=0.1)
    assert p.l_td == pytest.approx(0.8905, abs=1e-3)
    assert p.k_s == pytest.approx(14.565e3, rel=5e-3)
    assert p.b_a == pytest.approx(0.1631, abs=2e-3)
    assert result.span["thrust_estimate"] == pytest.approx(3.9059, abs=2e-3)
    assert result.span["total"] == pytest.approx(3.6945, abs=5e-3)
    assert result.sensitivities["liftoff_leg_length"] == pytest.approx(9.038, rel=1e-2)
    assert result.sensitivities["min_com_height"] == pytest.approx(-4.875, rel=1e-2)
