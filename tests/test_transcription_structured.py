"""The structured (per-interval) Jacobian and Hessian must equal CasADi's automatic ones."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ljump.transcription import Collocation, Mesh, MultipleShooting, NlpProblem
from ljump.transcription.structured import structured_hessian, structured_jacobian
from test_transcription_phases import projectile, stiff_problem
from test_transcription_slip import slip_problem

CASES = [
    pytest.param(lambda: slip_problem(MultipleShooting(intervals=12, substeps=2))[0], id="slip-ms"),
    pytest.param(lambda: slip_problem(Collocation(intervals=8, degree=3))[0], id="slip-radau"),
    pytest.param(
        lambda: projectile(Collocation(intervals=6, degree=2, scheme="legendre"), 10.0, 1.5)[0],
        id="projectile-legendre",
    ),
    pytest.param(
        lambda: stiff_problem(MultipleShooting(substeps=3, mesh=Mesh.graded(8, 0.05, 4)))[0],
        id="stiff-ms-graded",
    ),
]


def random_point(pr: NlpProblem, n_g: int, seed: int) -> list[np.ndarray | float]:
    rng = np.random.default_rng(seed)
    x = pr._guess_vector()
    return [x * (1 + 0.05 * rng.standard_normal(x.size)), pr._param_vector(), 0.7,
            rng.standard_normal(n_g)]


@pytest.mark.parametrize("make", CASES)
def test_structured_derivatives_equal_casadi(make) -> None:
    pr = make()
    x, p, f, g = pr._vectors()
    hess = structured_hessian(x, p, f, g, pr._blocks)
    jac = structured_jacobian(x, p, g, pr._blocks)
    assert hess is not None and jac is not None
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", g.numel())
    ref_hess = ca.Function("ref_h", [x, p, lam_f, lam_g],
                           [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])])
    ref_jac = ca.Function("ref_j", [x, p], [g, ca.jacobian(g, x)])
    for seed in (0, 1):
        xv, pv, lf, lg = random_point(pr, g.numel(), seed)
        h_ours = np.array(ca.densify(hess(xv, pv, lf, lg)))
        h_ref = np.array(ca.densify(ref_hess(xv, pv, lf, lg)))
        scale = max(1.0, np.abs(h_ref).max())
        np.testing.assert_allclose(h_ours, h_ref, atol=1e-10 * scale)
        g_ours, j_ours = jac(xv, pv)
        g_ref, j_ref = ref_jac(xv, pv)
        np.testing.assert_allclose(np.array(g_ours), np.array(g_ref), atol=1e-12)
        np.testing.assert_allclose(np.array(ca.densify(j_ours)), np.array(ca.densify(j_ref)),
                                   atol=1e-10 * max(1.0, np.abs(np.array(j_ref)).max()))


def test_nonlinear_use_of_block_outputs_falls_back_and_stays_exact() -> None:
    """A cost on the square of a path output makes the Lagrangian nonlinear in the block
    outputs: the structured Hessian declines, the solver uses CasADi's, results agree."""
    results = []
    for derivatives in ("structured", "casadi"):
        pr, dp = slip_problem(Collocation(intervals=8, degree=3))
        pr.derivatives = derivatives
        pr.objective("grf_effort", ca.sumsqr(dp.outputs("grf_z") / 1e3), weight=1e-3)
        x, p, f, g = pr._vectors()
        if derivatives == "structured":
            assert structured_hessian(x, p, f, g, pr._blocks) is None
        sol = pr.solve()
        assert sol.success
        assert "hessian" not in sol.stats["structured"]
        results.append(sol.objective)
    assert results[0] == pytest.approx(results[1], rel=1e-9)


def test_structured_and_casadi_solves_agree() -> None:
    sols = []
    for derivatives in ("structured", "casadi"):
        pr, _ = slip_problem(Collocation(intervals=10, degree=3))
        pr.derivatives = derivatives
        sols.append(pr.solve())
    assert sols[0].stats["structured"] == ("jacobian", "hessian")
    assert sols[1].stats["structured"] == ()
    assert sols[0].iterations == sols[1].iterations
    assert sols[0].objective == pytest.approx(sols[1].objective, rel=1e-10)


def test_block_outputs_passed_through_a_function_call_are_evaluated_at_the_actual_outputs() -> None:
    """Path outputs fed to a Function call (as a term library does): the reverse derivative of
    the call references every input, so d lag/d y contains y without depending on it; the
    structured Hessian must evaluate those expressions at the real outputs."""
    pr, dp = slip_problem(MultipleShooting(intervals=10, substeps=2))
    grf, force = dp.outputs("grf_z"), dp.outputs("spring_force")
    a = ca.MX.sym("a", grf.sparsity())
    b = ca.MX.sym("b", force.sparsity())
    pick = ca.Function("pick", [a, b], [3 * a - 2.0])  # ignores b
    pr.constraint("picked", pick(grf, force), upper=1e5, scale=1e3)
    x, p, f, g = pr._vectors()
    hess = structured_hessian(x, p, f, g, pr._blocks)
    assert hess is not None
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", g.numel())
    ref = ca.Function("ref", [x, p, lam_f, lam_g],
                      [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])])
    xv, pv, lf, lg = random_point(pr, g.numel(), 3)
    h_ref = np.array(ca.densify(ref(xv, pv, lf, lg)))
    np.testing.assert_allclose(np.array(ca.densify(hess(xv, pv, lf, lg))), h_ref,
                               atol=1e-10 * np.abs(h_ref).max())


def test_derivative_hook_sees_every_local_derivative_function() -> None:
    pr, _ = slip_problem(Collocation(intervals=6, degree=3))
    seen: list[str] = []

    def hook(fn: ca.Function) -> ca.Function:
        seen.append(fn.name())
        return fn

    pr.derivative_hook = hook
    sol = pr.solve()
    assert sol.success and sol.stats["structured"] == ("jacobian", "hessian")
    assert any(name.endswith("_local_hess") for name in seen)
    assert any(name.endswith("_local_jac") for name in seen)
