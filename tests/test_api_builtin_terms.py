"""Built-in optional terms (ljump/jump/builtin_terms.py) solved and checked independently:
on the NLP trajectory's dense samples and on the adaptive re-simulation, and their reported
sensitivities against finite-difference re-solves."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import ljump
from ljump.jump.pipeline import resimulate as pipeline_resimulate

FAST = {"transcription.intervals": 12, "transcription.graded_intervals": 4}


@pytest.fixture(scope="module")
def cfg() -> ljump.Config:
    return ljump.update_config(ljump.load_config(), FAST)


@pytest.fixture(scope="module")
def gait(cfg: ljump.Config) -> Any:
    return ljump.solve_gait(6.0, cfg)


@pytest.fixture(scope="module")
def free(cfg: ljump.Config, gait: Any) -> ljump.StepSolution:
    sol = ljump.build_thrust(cfg, gait).solve()
    assert sol.success
    return sol


def spring_force_vectors(sol: ljump.StepSolution) -> np.ndarray:
    """f_s r_hat on the trajectory samples [N] (n x 3), from m1's position p1 (Table II)."""
    t = sol.trajectory
    p1 = np.asarray(t["p1"])
    return np.asarray(t["spring_force"]).reshape(-1, 1) * p1 / np.linalg.norm(p1, axis=1,
                                                                            keepdims=True)


def resimulate(problem: ljump.StepProblem, sol: ljump.StepSolution) -> Any:
    return pipeline_resimulate(sol, problem.spec, problem.params)


def test_free_optimum_leans_beyond_a_low_friction_cone(free: ljump.StepSolution) -> None:
    f = spring_force_vectors(free)
    loaded = f[:, 2] > 100.0
    ratio = np.linalg.norm(f[loaded, :2], axis=1) / f[loaded, 2]
    assert ratio.max() > 0.45  # so mu = 0.4 must bind


def test_friction_cone_binds_and_holds_between_nodes(cfg: ljump.Config, gait: Any,
                                                     free: ljump.StepSolution) -> None:
    mu = 0.4
    problem = ljump.build_thrust(ljump.update_config(cfg, {"thrust.terms.friction_cone.mu": mu}),
                                 gait)
    sol = problem.solve()
    assert sol.success
    cone = sol.terms["friction_cone"]
    assert cone.active and cone.sensitivity < 0  # a looser cone (lower bound < 0) would help
    assert sol.terms["span"].value < free.terms["span"].value - 0.05
    f = spring_force_vectors(sol)
    # on the dense samples (between collocation nodes too, and next to the end points that
    # the term leaves out, where f_s -> 0): the slip margin mu F_z - ||F_xy|| stays above a
    # few newtons below zero, and where the leg pushes hard the cone holds to 1%
    margin = mu * f[:, 2] - np.linalg.norm(f[:, :2], axis=1)
    assert margin.min() >= -10.0
    loaded = f[:, 2] > 1000.0
    ratio = np.linalg.norm(f[loaded, :2], axis=1) / f[loaded, 2]
    assert ratio.max() <= mu * 1.01
    # the adaptive re-simulation obeys it as well: |r_hat| = 1, so ||F_xy|| follows from
    # f_s and its vertical part f_s r_z
    sim = resimulate(problem, sol)
    fs, fz = np.asarray(sim.spring_force), np.asarray(sim.spring_grf_z)
    fxy = np.sqrt(np.maximum(fs ** 2 - fz ** 2, 0.0))
    assert (mu * fz - fxy).min() >= -10.0
    loaded = fz > 1000.0
    assert (fxy[loaded] / fz[loaded]).max() <= mu * 1.01


def test_max_horizontal_force_holds(cfg: ljump.Config, gait: Any,
                                    free: ljump.StepSolution) -> None:
    limit = 500.0
    assert np.linalg.norm(spring_force_vectors(free)[:, :2], axis=1).max() > limit + 100
    problem = ljump.build_thrust(cfg, gait, hooks=[ljump.max_horizontal_force(limit)])
    sol = problem.solve()
    assert sol.success and sol.terms["max_horizontal_grf"].active
    assert sol.terms["max_horizontal_grf"].value == pytest.approx(limit, abs=1.0)
    peak = np.linalg.norm(spring_force_vectors(sol)[:, :2], axis=1).max()
    assert peak <= limit * 1.02


def test_board_and_obstacle_on_the_resimulation(cfg: ljump.Config, gait: Any,
                                                free: ljump.StepSolution) -> None:
    board_x, x0, x1, h = 1.45, 2.6, 3.2, 1.32
    problem = ljump.build_thrust(cfg, gait, hooks=[ljump.board(board_x),
                                                   ljump.obstacle_clearance(x0, x1, h)])
    sol = problem.solve()
    assert sol.success
    assert sol.terms["board"].active and sol.terms["obstacle_clearance"].active
    sim = resimulate(problem, sol)
    assert sim.foot_position[0] == pytest.approx(board_x, abs=1e-4)
    p, v, g = sim.liftoff_position, sim.liftoff_velocity, problem.params.g
    assert p[0] < x0
    xs = np.linspace(x0, x1, 101)
    t = (xs - p[0]) / v[0]
    z = p[2] + v[2] * t - 0.5 * g * t ** 2
    assert z.min() >= h - 2e-3
    # the free optimum would have passed below the bar
    lo_p, lo_v = free.values["liftoff_position"], free.values["liftoff_velocity"]
    t_free = (x0 - lo_p[0]) / lo_v[0]
    assert lo_p[2] + lo_v[2] * t_free - 0.5 * g * t_free ** 2 < h - 0.05


def test_obstacle_sensitivity_matches_finite_difference(cfg: ljump.Config, gait: Any) -> None:
    """The reported d span / d bar height equals the span change of a re-solve."""
    x0, x1, h, dh = 2.6, 3.0, 1.25, 2e-3
    problem = ljump.build_thrust(cfg, gait, hooks=[ljump.obstacle_clearance(x0, x1, h)])
    base = problem.solve()
    assert base.success and base.terms["obstacle_clearance"].active
    reported = base.terms["obstacle_clearance"].sensitivity
    problem.set_bounds("obstacle_clearance", lower=h + dh)
    up = problem.solve(warm_start=base)
    problem.set_bounds("obstacle_clearance", lower=h - dh)
    down = problem.solve(warm_start=base)
    assert up.success and down.success
    fd = (up.terms["span"].value - down.terms["span"].value) / (2 * dh)
    assert reported < 0
    assert reported == pytest.approx(fd, rel=0.05)
    assert up.terms["obstacle_clearance"].lower == pytest.approx(h + dh)


def test_warm_start_across_a_term_switch_is_skipped(cfg: ljump.Config, gait: Any,
                                                    free: ljump.StepSolution) -> None:
    """A sweep case with an extra term must not be warm-started from one without it."""
    from types import SimpleNamespace

    from ljump.jump.pipeline import _compatible

    with_cone = ljump.build_thrust(cfg, gait, hooks=[ljump.friction_cone(0.8)])
    same = ljump.build_thrust(cfg, gait)
    previous = SimpleNamespace(thrust=free)
    assert _compatible(previous, "thrust", with_cone) is None  # type: ignore[arg-type]
    assert _compatible(previous, "thrust", same) is free  # type: ignore[arg-type]
