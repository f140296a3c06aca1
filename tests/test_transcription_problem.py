"""Tests of the named-term NLP builder (ljump.transcription.problem) on tiny analytic NLPs."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ljump.errors import ConfigError, InfeasibleError, LjumpError, SolverError
from ljump.transcription.problem import NlpProblem


def circle_problem(scale_c: float = 1.0, scale_x: float = 1.0) -> NlpProblem:
    """max x0*x1 subject to x0 + 2 x1 <= 4 (named 'budget') and x0 <= 1.5 (a variable bound).

    Optimum: x0 = 1.5 (bound active), x1 = (4 - 1.5)/2 = 1.25, objective 1.875.
    d obj/d budget = x0/2 = 0.75; d obj/d ub(x0) = x1 - x0/2 = 0.5.
    """
    pr = NlpProblem("circle")
    x = pr.variable("x", 2, lower=0.0, upper=[1.5, np.inf], scale=scale_x, guess=[0.5, 0.5])
    pr.constraint("budget", x[0] + 2 * x[1], upper=4.0, scale=scale_c)
    pr.objective("product", x[0] * x[1], sense="max")
    return pr


@pytest.mark.parametrize("scale_c, scale_x", [(1.0, 1.0), (10.0, 0.1)])
def test_named_terms_report_value_bounds_activity_and_multiplier(scale_c: float, scale_x: float) -> None:
    sol = circle_problem(scale_c, scale_x).solve()
    assert sol.success and sol.status == "Solve_Succeeded"
    assert sol.sense == "max"
    np.testing.assert_allclose(sol.variables["x"], [1.5, 1.25], atol=1e-6)
    assert sol.objective == pytest.approx(1.875, abs=1e-6)
    assert sol.objectives["product"] == pytest.approx(1.875, abs=1e-6)
    budget = sol.constraints["budget"]
    assert budget.kind == "point"
    np.testing.assert_allclose(budget.value, [4.0], atol=1e-6)
    assert budget.upper[0] == 4.0 and budget.lower[0] == -np.inf
    assert budget.active.tolist() == [True]
    # L = F + lam g with F = -product (minimized): an active upper bound gives lam = 0.75 > 0.
    np.testing.assert_allclose(budget.multiplier, [0.75], rtol=1e-5)
    np.testing.assert_allclose(sol.bound_sensitivity("budget"), [0.75], rtol=1e-5)
    bounds = sol.bounds["x"]
    assert bounds.active.tolist() == [True, False]
    np.testing.assert_allclose(sol.bound_sensitivity("x"), [0.5, 0.0], atol=1e-6)
    assert budget.max_violation < 1e-6


def test_bound_sensitivity_matches_finite_difference_resolves() -> None:
    """Parametric NLP with a nonlinear constraint and a min objective; FD with set_bounds."""
    pr = NlpProblem("parametric")
    x = pr.variable("x", 2, guess=[1.0, 1.0], scale=[1.0, 10.0])
    pr.constraint("disk", x[0] ** 2 + 3 * x[1] ** 2, upper=2.0, scale=5.0)
    pr.constraint("floor", x[1] - 0.2 * x[0], lower=0.5)
    pr.objective("energy", (x[0] - 3) ** 2 + (x[1] - 2) ** 2 + 0.5 * x[0] * x[1], weight=2.0)
    base = pr.solve()
    assert base.success
    assert base.constraints["disk"].active[0]
    for name, side, value in (("disk", "upper", 2.0), ("floor", "lower", 0.5)):
        step = 1e-4 * max(1.0, abs(value))
        pr.set_bounds(name, **{side: value + step})
        plus = pr.solve()
        pr.set_bounds(name, **{side: value - step})
        minus = pr.solve()
        pr.set_bounds(name, **{side: value})
        fd = (plus.objective - minus.objective) / (2 * step)
        analytic = float(base.bound_sensitivity(name)[0])
        assert base.constraints[name].active[0], name
        assert abs(fd) > 1e-3, name  # the bound really matters, so the check has teeth
        assert analytic == pytest.approx(fd, rel=1e-2), name
    # Re-solving with new bounds reused the single cached solver.
    assert len(pr._solvers) == 1


def test_max_sense_sensitivity_is_of_the_maximized_quantity() -> None:
    """max -(x-2)^2 s.t. x <= u: optimum -(u-2)^2 for u < 2; d/du = -2(u-2) > 0."""
    pr = NlpProblem("max")
    x = pr.variable("x", guess=0.0)
    pr.constraint("cap", x, upper=1.0)
    pr.objective("score", -((x - 2) ** 2), sense="max")
    sol = pr.solve()
    assert sol.objective == pytest.approx(-1.0, abs=1e-7)
    np.testing.assert_allclose(sol.bound_sensitivity("cap"), [2.0], rtol=1e-6)


def test_parameter_sensitivity_and_value() -> None:
    pr = NlpProblem("param")
    x = pr.variable("x", guess=0.0)
    a = pr.parameter("a", value=1.0)
    pr.constraint("link", x - a, lower=0.0)  # x >= a
    pr.objective("cost", x**2 + x)
    sol = pr.solve()
    assert sol.variables["x"][0] == pytest.approx(1.0, abs=1e-7)
    # d(a^2 + a)/da = 3 at a = 1
    np.testing.assert_allclose(sol.parameter_sensitivity("a"), [3.0], rtol=1e-6)
    assert sol.value(3 * x + a)[0, 0] == pytest.approx(4.0, abs=1e-6)
    pr.set_parameter("a", 2.0)
    sol2 = pr.solve()
    assert sol2.variables["x"][0] == pytest.approx(2.0, abs=1e-7)
    assert sol2.parameters["a"][0] == 2.0
    with pytest.raises(ConfigError):
        sol.value(ca.MX.sym("stranger"))


def test_duplicate_names_and_bad_arguments_are_rejected() -> None:
    pr = NlpProblem("dup")
    x = pr.variable("x")
    pr.constraint("c", x, upper=1.0)
    with pytest.raises(ConfigError, match="'c'"):
        pr.constraint("c", 2 * x, upper=1.0)
    with pytest.raises(ConfigError, match="'x'"):
        pr.objective("x", x)
    with pytest.raises(ConfigError, match="kind"):
        pr.constraint("d", x, kind="sometimes")
    with pytest.raises(ConfigError):
        pr.variable("y", 3, lower=[0, 0])
    with pytest.raises(ConfigError):
        pr.variable("z", scale=0.0)
    with pytest.raises(ConfigError):
        pr.set_guess("nope", 1.0)
    assert issubclass(ConfigError, LjumpError)


def test_infeasible_problem_raises_infeasible_error_naming_the_constraint() -> None:
    pr = NlpProblem("infeasible")
    x = pr.variable("x", guess=0.0)
    pr.constraint("at_least_two", x, lower=2.0)
    pr.constraint("at_most_one", x, upper=1.0)
    pr.objective("zero", 0 * x)
    sol = pr.solve()
    assert not sol.success
    assert sol.status == "Infeasible_Problem_Detected"
    with pytest.raises(InfeasibleError) as err:
        sol.raise_for_status()
    message = str(err.value)
    assert "\n" not in message
    assert "Infeasible_Problem_Detected" in message
    assert "at_least_two" in message or "at_most_one" in message


def test_non_convergence_returns_last_iterate_and_raise_names_violation() -> None:
    pr = NlpProblem("slow")
    x = pr.variable("x", 3, guess=[3.0, -2.0, 1.0])
    pr.constraint("sphere", ca.sumsqr(x), lower=1.0, upper=1.0)
    pr.objective("rosen", (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2 + x[2])
    sol = pr.solve(ipopt_options={"max_iter": 2})
    assert not sol.success
    assert sol.status == "Maximum_Iterations_Exceeded"
    assert sol.iterations == 2
    assert sol.variables["x"].shape == (3,)
    assert sol.constraints["sphere"].max_violation > 1e-6
    with pytest.raises(SolverError, match="sphere"):
        sol.raise_for_status()
    full = pr.solve()
    assert full.success
    full.raise_for_status()  # no exception on success


def test_warm_start_reduces_iterations() -> None:
    pr = NlpProblem("warm")
    x = pr.variable("x", 4, guess=0.1)
    pr.constraint("ball", ca.sumsqr(x), upper=1.0)
    pr.constraint("plane", x[0] + x[1] - x[2], lower=0.3)
    pr.objective("lin", -ca.dot(ca.DM([1.0, 2.0, 3.0, 4.0]), x) + ca.sumsqr(x - 0.2) ** 2)
    first = pr.solve()
    assert first.success
    pr.set_bounds("ball", upper=1.02)
    cold = pr.solve()
    warm = pr.solve(warm_start=first)
    assert cold.success and warm.success
    assert warm.objective == pytest.approx(cold.objective, rel=1e-7)
    assert warm.iterations < cold.iterations
    with pytest.raises(ConfigError):
        other = NlpProblem("other")
        other.variable("y")
        other.objective("o", other.variable_expr("y") ** 2)
        other.solve(warm_start=first)


def test_matrix_variables_and_per_element_bounds() -> None:
    pr = NlpProblem("matrix")
    m = pr.variable("m", (2, 3), lower=[0.0, -1.0], scale=[1.0, 100.0])
    assert m.shape == (2, 3)
    pr.objective("fit", ca.sumsqr(m - ca.DM([[1, -2, 3], [-4, 5, -6]])))
    sol = pr.solve()
    expected = np.array([[1.0, 0.0, 3.0], [-1.0, 5.0, -1.0]])
    np.testing.assert_allclose(sol.variables["m"], expected, atol=1e-6)
    assert sol.bounds["m"].active.reshape(2, 3, order="F").tolist() == [
        [False, True, False],
        [True, False, True],
    ]
    assert sol.stats["build_time"] > 0 and sol.stats["t_wall_total"] > 0


def test_solutions_pickle_without_the_evaluator_and_still_warm_start() -> None:
    import pickle

    pr = circle_problem()
    sol = pr.solve()
    copy = pickle.loads(pickle.dumps(sol))
    np.testing.assert_array_equal(copy.x, sol.x)
    assert copy.constraints["budget"].active.tolist() == [True]
    np.testing.assert_allclose(copy.bound_sensitivity("budget"), sol.bound_sensitivity("budget"))
    with pytest.raises(LjumpError):
        copy.value(pr.variable_expr("x"))
    again = pr.solve(warm_start=copy)
    assert again.success and again.iterations <= 2
