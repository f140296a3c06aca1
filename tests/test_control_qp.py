"""build_qp structure, the dynamics at the QP solution, warm starts and the failure path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
pytest.importorskip("proxsuite")

from ljump.control.contacts import ContactSet, FootContact  # noqa: E402
from ljump.control.qp import N_BASE, QpProblem, QpSolver, build_qp  # noqa: E402
from ljump.control.state import RobotState  # noqa: E402
from ljump.control.tasks import CentroidalMomentumTask, OrientationTask, PostureTask  # noqa: E402

FEET = ("rleg_effector_body", "lleg_effector_body")
TORSO = "chest2_body"
POINTS = np.array([[0.1, 0.05, 0.0], [0.1, -0.05, 0.0], [-0.05, 0.05, 0.0], [-0.05, -0.05, 0.0]])


@pytest.fixture(scope="module")
def model() -> pin.Model:
    return pin.buildSampleModelHumanoid()


@pytest.fixture(scope="module")
def state(model: pin.Model) -> RobotState:
    rng = np.random.default_rng(3)
    q = pin.randomConfiguration(model, -0.3 * np.ones(model.nq), 0.3 * np.ones(model.nq))
    return RobotState.compute(model, model.createData(), q, 0.5 * rng.standard_normal(model.nv), (*FEET, TORSO))


def _contacts(n: int) -> ContactSet:
    cs = ContactSet()
    for name, frame in list(zip(("right", "left"), FEET))[:n]:
        cs.add(FootContact(name, frame, POINTS, mu=0.7, min_normal_force=10.0, max_normal_force=2000.0))
    return cs


def _tasks(model: pin.Model, state: RobotState) -> list:
    com = CentroidalMomentumTask()
    com.set_target(state.com + np.array([0.0, 0.0, 0.02]))
    posture = PostureTask(model, [model.names[i] for i in range(2, model.njoints)], weight=1e-2)
    posture.set_target_from_configuration(pin.neutral(model))
    return [com, OrientationTask(TORSO), posture]


def _problem(model: pin.Model, state: RobotState, n_contacts: int, limit: float = 300.0) -> QpProblem:
    return build_qp(
        state, _tasks(model, state), _contacts(n_contacts), torque_limits=np.full(model.nv - N_BASE, limit)
    )


@pytest.mark.parametrize("n_contacts", [0, 1, 2])
def test_build_qp_shapes(model, state, n_contacts) -> None:
    p = _problem(model, state, n_contacts)
    nv, na, nf = model.nv, model.nv - N_BASE, 12 * n_contacts
    assert p.n == nv + nf
    assert p.H.shape == (p.n, p.n) and p.g.shape == (p.n,)
    assert p.A.shape == (N_BASE + 6 * n_contacts, p.n) and p.b.shape == (p.A.shape[0],)
    # torque rows + per point (4 facets + unilateral) + one total-normal-force row per foot
    assert p.C.shape == (na + n_contacts * (4 * 5 + 1), p.n)
    assert p.l.shape == p.u.shape == (p.C.shape[0],)
    np.testing.assert_allclose(p.H, p.H.T, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(p.H) > 0)


@pytest.mark.parametrize("n_contacts", [1, 2])
def test_solution_satisfies_floating_base_dynamics(model, state, n_contacts) -> None:
    p = _problem(model, state, n_contacts)
    sol = QpSolver().solve(p)
    assert sol.ok, sol.status
    qdd, tau = p.accelerations(sol.x), p.torques(sol.x)
    contacts = list(_contacts(n_contacts))
    jc = np.vstack([c.force_jacobian(state) for c in contacts])
    f = np.concatenate([p.forces(sol.x)[c.name].ravel() for c in contacts])
    lhs = state.mass_matrix @ qdd + state.nonlinear
    rhs = np.r_[np.zeros(N_BASE), tau] + jc.T @ f
    np.testing.assert_allclose(lhs, rhs, atol=1e-6 * (1 + np.abs(lhs).max()))
    # Inequalities hold (friction pyramid, unilateral, torque limits) ...
    cx = p.C @ sol.x
    assert np.all(cx >= p.l - 1e-5) and np.all(cx <= p.u + 1e-5)
    assert np.all(np.abs(tau) <= 300.0 + 1e-5)
    for c in contacts:
        fc = p.forces(sol.x)[c.name]
        assert np.all(fc[:, 2] >= -1e-6)
        assert np.all(np.abs(fc[:, :2]) <= c.mu * fc[:, 2:3] + 1e-5)
        # ... and the stance feet do not accelerate (up to the damping of their velocity).
        fs = state.frame(c.frame)
        np.testing.assert_allclose(fs.jacobian @ qdd + fs.drift, -c.motion_damping * fs.velocity, atol=1e-5)


def test_dynamics_equation_against_pinocchio_rnea(model, state) -> None:
    """τ from the QP equals RNEA's inverse dynamics with the contact forces as external forces."""
    p = _problem(model, state, 2)
    sol = QpSolver().solve(p)
    qdd = p.accelerations(sol.x)
    jc = np.vstack([c.force_jacobian(state) for c in _contacts(2)])
    f = sol.x[model.nv :]
    tau_full = pin.rnea(model, model.createData(), state.q, state.v, qdd) - jc.T @ f
    # rnea does not include the armature; the sample model has none
    np.testing.assert_allclose(tau_full[N_BASE:], p.torques(sol.x), atol=1e-6 * (1 + np.abs(tau_full).max()))
    np.testing.assert_allclose(tau_full[:N_BASE], 0.0, atol=1e-6 * (1 + np.abs(tau_full).max()))


def test_solver_warm_starts_and_reinitialises_on_contact_switch(model, state) -> None:
    solver = QpSolver(warm_start=True)
    first = solver.solve(_problem(model, state, 2))
    again = solver.solve(_problem(model, state, 2))
    switched = solver.solve(_problem(model, state, 1))
    assert first.reinitialized and not again.reinitialized and switched.reinitialized
    assert again.ok and switched.ok
    assert again.iterations <= first.iterations
    np.testing.assert_allclose(again.x, first.x, atol=1e-5)


def test_solver_starts_cold_by_default(model, state) -> None:
    """Without ``warm_start`` an update solves from ProxSuite's default point: as many
    iterations as the first solve, the same solution (to rounding)."""
    solver = QpSolver()
    first = solver.solve(_problem(model, state, 2))
    again = solver.solve(_problem(model, state, 2))
    assert not again.reinitialized and again.ok
    assert again.iterations == first.iterations > 1
    np.testing.assert_allclose(again.x, first.x, rtol=1e-9, atol=1e-9)


def test_infeasible_qp_is_reported_not_raised(model, state) -> None:
    p = _problem(model, state, 2)
    bad = dataclasses.replace(p, l=p.u + 1.0)  # every inequality row has lower > upper
    solver = QpSolver(max_iter=50)
    sol = solver.solve(bad)
    assert not sol.ok
    assert solver.failures == 1
    # the solver recovers on the next, feasible problem
    assert solver.solve(p).ok


def test_friction_pyramid_is_inscribed_in_the_cone() -> None:
    c = FootContact("c", "frame", POINTS[:1], mu=0.5, facets=4)
    fc = c.friction_constraints()
    # a force on the cone boundary along a diagonal violates the inscribed pyramid ...
    f_diag = np.array([0.5 / np.sqrt(2) * 1.01, 0.5 / np.sqrt(2) * 1.01, 1.0]) * np.sqrt(2)
    f_inside = np.array([0.3, 0.0, 1.0])
    ok = lambda f: bool(np.all(fc.matrix @ f <= fc.upper + 1e-12) and np.all(fc.matrix @ f >= fc.lower - 1e-12))  # noqa: E731
    assert not ok(f_diag)
    assert ok(f_inside)
    assert not ok(np.array([0.0, 0.0, -1.0]))  # unilateral


def test_joint_limit_rows_keep_joints_inside(model, state) -> None:
    na = model.nv - N_BASE
    qa = state.q[model.nq - na :]
    lo, hi = qa - 0.01, qa + 0.01  # tight box around the current posture
    p = build_qp(
        state, _tasks(model, state), _contacts(0), torque_limits=np.full(na, 1e4), joint_limits=(lo, hi), limit_horizon=0.05
    )
    sol = QpSolver().solve(p)
    assert sol.ok
    qdd = p.accelerations(sol.x)[N_BASE:]
    h = 0.05
    q_next = qa + state.v[N_BASE:] * h + 0.5 * qdd * h * h
    # rows whose bounds did not cross must be honoured exactly
    crossed = 2 * (lo - qa - state.v[N_BASE:] * h) > 2 * (hi - qa - state.v[N_BASE:] * h)
    assert np.all((q_next >= lo - 1e-6) | crossed) and np.all((q_next <= hi + 1e-6) | crossed)


def test_solver_keeps_one_qp_object_for_fixed_dimensions(model, state) -> None:
    solver = QpSolver()
    solver.solve(_problem(model, state, 2))
    first = solver._qp
    bad = dataclasses.replace(_problem(model, state, 2), l=_problem(model, state, 2).u + 1.0)
    assert not QpSolver(max_iter=20).solve(bad).ok
    assert not solver.solve(bad).ok
    after = solver.solve(_problem(model, state, 2))
    assert after.ok and after.reinitialized  # cold re-init after the failure ...
    assert solver._qp is first  # ... of the same ProxQP object
    solver.solve(_problem(model, state, 1))
    assert solver._qp is not first  # a contact switch changes the dimensions
