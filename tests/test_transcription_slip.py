"""A free-time planar SLIP stance (a small cousin of the thrust NLP), written independently of
ljump.templates: both transcriptions must agree, match an adaptive re-simulation, and give
bound sensitivities that match finite-difference re-solves."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ljump.transcription import Collocation, DiscretePhase, MultipleShooting, NlpProblem, Phase

G = 9.81
MASS = 80.0  # [kg]
REST_LENGTH = 1.0  # [m]
GRF_LIMIT = 4.0 * MASS * G  # [N]


def slip2d() -> ca.Function:
    """x = [x, z, vx, vz] of the CoM relative to the foot [m, m/s]; p = [k [N/m], r0 [m]]."""
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 2)
    pos, vel = x[:2], x[2:]
    r = ca.norm_2(pos)
    force = p[0] * (p[1] - r)
    acc = force * pos / r / MASS - ca.vertcat(0, G)
    return ca.Function(
        "slip2d", [x, p], [ca.vertcat(vel, acc), force, force * pos[1] / r, r],
        ["x", "p"], ["xdot", "spring_force", "grf_z", "leg_length"],
    )


def slip_problem(transcription, grf_limit: float = GRF_LIMIT) -> tuple[NlpProblem, DiscretePhase]:
    """Max flight span after one stance from a 5 m/s top of flight at 1.1 m.

    Variables: touchdown angle theta [rad], stiffness k [N/m] (scaled 1e4), stance time T [s].
    Touchdown is closed form; liftoff at rest length; vertical GRF bounded on the path."""
    pr = NlpProblem("slip2d")
    theta = pr.variable("theta", lower=0.05, upper=0.9, guess=0.3)
    k = pr.variable("k", lower=5e3, upper=1e5, scale=1e4, guess=2e4)
    duration = pr.variable("T", lower=0.05, upper=0.4, scale=0.1, guess=0.16)
    z_td = REST_LENGTH * ca.cos(theta)
    vz_td = -ca.sqrt(2 * G * (1.1 - z_td))
    x0 = ca.vertcat(-REST_LENGTH * ca.sin(theta), z_td, 5.0, vz_td)
    phase = Phase("stance", slip2d(), x0, ca.vertcat(k, REST_LENGTH), duration,
                  state_scale=np.array([0.3, 1.0, 5.0, 1.0]))
    dp = transcription.discretize(pr, phase)
    dp.path_constraint(pr, "grf_z", "grf_z", upper=grf_limit, scale=1e3)
    dp.path_constraint(pr, "spring_force", "spring_force", lower=0.0, scale=1e3,
                       start=False, end=False)
    xf = dp.final_state
    pr.constraint("liftoff", ca.norm_2(xf[:2]), lower=REST_LENGTH, upper=REST_LENGTH)
    t_flight = (xf[3] + ca.sqrt(xf[3] ** 2 + 2 * G * (xf[1] - 0.7))) / G
    pr.objective("span", xf[0] + xf[2] * t_flight, sense="max")
    return pr, dp


def test_transcriptions_agree_and_match_resimulation() -> None:
    results = {}
    for label, transcription in (
        ("ms", MultipleShooting(intervals=60, substeps=2)),
        ("radau", Collocation(intervals=30, degree=3)),
    ):
        pr, dp = slip_problem(transcription)
        sol = pr.solve()
        assert sol.success, (label, sol.status)
        assert sol.constraints["grf_z"].active.any()
        theta = float(sol.variables["theta"][0])
        assert 0.1 < theta < 0.85  # interior optimum, decided by the GRF limit
        check = dp.resimulate(sol)
        assert check["success"] and check["error"] < 1e-4, (label, check["error"])
        results[label] = sol
    ms, radau = results["ms"], results["radau"]
    # Different point sets sample the GRF peak differently: agreement to 0.2%.
    assert ms.objective == pytest.approx(radau.objective, rel=2e-3)
    for name in ("theta", "k", "T"):
        assert ms.variables[name][0] == pytest.approx(radau.variables[name][0], rel=1e-2), name
    assert ms.bound_sensitivity("grf_z").sum() == pytest.approx(
        radau.bound_sensitivity("grf_z").sum(), rel=5e-2
    )


def test_path_bound_sensitivity_matches_finite_difference() -> None:
    pr, _ = slip_problem(Collocation(intervals=15, degree=3))
    base = pr.solve()
    assert base.success
    analytic = float(base.bound_sensitivity("grf_z").sum())  # all path elements move together
    assert analytic > 0  # a larger force limit allows a longer jump
    step = 1.0  # [N] of a 3139 N limit
    pr.set_bounds("grf_z", upper=GRF_LIMIT + step)
    plus = pr.solve(warm_start=base)
    pr.set_bounds("grf_z", upper=GRF_LIMIT - step)
    minus = pr.solve(warm_start=base)
    assert plus.success and minus.success
    fd = (plus.objective - minus.objective) / (2 * step)
    assert analytic == pytest.approx(fd, rel=1e-2)
    cold = pr.solve()
    assert minus.iterations < cold.iterations


def test_trajectory_reports_outputs_on_a_dense_time_axis() -> None:
    pr, dp = slip_problem(Collocation(intervals=15, degree=3))
    sol = pr.solve()
    traj = dp.trajectory(sol, samples_per_interval=6)
    assert traj["t"].shape == (15 * 6 + 1,)
    assert np.all(np.diff(traj["t"]) > 0)
    assert traj["t"][-1] == pytest.approx(sol.variables["T"][0])
    assert traj["x"].shape == (traj["t"].size, 4)
    np.testing.assert_allclose(traj["leg_length"], np.hypot(traj["x"][:, 0], traj["x"][:, 1]))
    # Energy is conserved by the SLIP: the interpolated trajectory should show it.
    k = sol.variables["k"][0]
    energy = (0.5 * MASS * (traj["x"][:, 2] ** 2 + traj["x"][:, 3] ** 2) + MASS * G * traj["x"][:, 1]
              + 0.5 * k * (REST_LENGTH - traj["leg_length"]) ** 2)
    assert np.ptp(energy) / energy[0] < 1e-4
    # The sampled GRF peak exceeds the limit only slightly between constrained points.
    assert traj["grf_z"].max() < GRF_LIMIT * 1.01
