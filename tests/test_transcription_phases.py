"""Tests of the phase transcriptions against analytic optima; both strategies must agree."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from ljump.errors import ConfigError
from ljump.transcription import Collocation, Mesh, MultipleShooting, NlpProblem, Phase
from ljump.transcription.collocation import collocation_coefficients

G = 9.81
TRANSCRIPTIONS = [
    pytest.param(lambda mesh=None: MultipleShooting(intervals=20, substeps=2, mesh=mesh), id="ms"),
    pytest.param(lambda mesh=None: Collocation(intervals=10, degree=3, mesh=mesh), id="radau"),
    pytest.param(
        lambda mesh=None: Collocation(intervals=10, degree=3, scheme="legendre", mesh=mesh),
        id="legendre",
    ),
]


def ballistic() -> ca.Function:
    """Planar point mass in gravity: x = [x, z, vx, vz] [m, m/s]; output 'height' = z."""
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 0)
    return ca.Function(
        "ballistic", [x, p], [ca.vertcat(x[2], x[3], 0, -G), x[1]], ["x", "p"], ["xdot", "height"]
    )


def projectile(transcription, speed: float = 10.0, ceiling: float | None = None):
    """max range of a projectile from the ground with |v0| <= speed, landing at z = 0."""
    pr = NlpProblem("projectile")
    v0 = pr.variable("v0", 2, lower=0.0, guess=[6.0, 6.0])
    duration = pr.variable("T", lower=0.05, upper=5.0, guess=1.2)
    pr.constraint("speed", ca.sumsqr(v0), upper=speed**2, scale=speed**2)
    phase = Phase("flight", ballistic(), ca.vertcat(0, 0, v0), ca.MX(0, 1), duration)
    dp = transcription.discretize(pr, phase)
    pr.constraint("land", dp.final_state[1], lower=0.0, upper=0.0)
    dp.path_constraint(pr, "above_ground", "height", lower=0.0)
    if ceiling is not None:
        dp.path_constraint(pr, "ceiling", "height", upper=ceiling, points="nodes")
    pr.objective("range", dp.final_state[0], sense="max")
    return pr, dp


@pytest.mark.parametrize("make", TRANSCRIPTIONS)
def test_projectile_range_is_maximal_at_45_degrees(make) -> None:
    pr, _ = projectile(make())
    sol = pr.solve()
    assert sol.success
    v = sol.variables["v0"]
    assert math.degrees(math.atan2(v[1], v[0])) == pytest.approx(45.0, abs=1e-4)
    assert sol.objective == pytest.approx(100.0 / G, rel=1e-8)
    # d range / d (speed^2 bound) = 1/g
    np.testing.assert_allclose(sol.bound_sensitivity("speed"), [1.0 / G], rtol=1e-5)


@pytest.mark.parametrize("make", TRANSCRIPTIONS)
def test_ceiling_path_constraint_is_active_with_analytic_sensitivity(make) -> None:
    """With apex height H < V^2/(4g): vz = sqrt(2gH), vx = sqrt(V^2 - 2gH), R = 2 vx vz / g.

    The apex is at T/2, which is a mesh node of these even uniform meshes, so the node-wise
    ceiling is exact."""
    speed, ceiling = 10.0, 1.5
    pr, dp = projectile(make(), speed, ceiling)
    sol = pr.solve()
    assert sol.success
    vz, vx = math.sqrt(2 * G * ceiling), math.sqrt(speed**2 - 2 * G * ceiling)
    assert sol.objective == pytest.approx(2 * vx * vz / G, rel=1e-7)
    term = sol.constraints["ceiling"]
    assert term.kind == "path"
    assert term.value.size == dp.intervals + 1
    mid = dp.intervals // 2
    assert term.active[mid] and term.active.sum() == 1
    assert term.value.max() == pytest.approx(ceiling, abs=1e-7)
    # Raising the ceiling everywhere by dH changes R by sum of the element sensitivities.
    d_range = (2 / G) * (vz * (-G) / vx + vx * G / vz)
    assert float(sol.bound_sensitivity("ceiling").sum()) == pytest.approx(d_range, rel=1e-5)


def damped_spring(omega: float, zeta: float) -> ca.Function:
    """x'' = -omega^2 x - 2 zeta omega x' (x [m]); output 'compression' = -x."""
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 0)
    xdot = ca.vertcat(x[1], -(omega**2) * x[0] - 2 * zeta * omega * x[1])
    return ca.Function("spring", [x, p], [xdot, -x[0]], ["x", "p"], ["xdot", "compression"])


@pytest.mark.parametrize("make", TRANSCRIPTIONS)
def test_free_final_time_liftoff_of_a_damped_spring(make) -> None:
    """Touch down at rest length with v = -1 m/s; lift off when x returns to 0 while the
    spring stayed compressed: T = pi / omega_d, v_LO = exp(-zeta omega T)."""
    omega, zeta = 20.0, 0.1
    omega_d = omega * math.sqrt(1 - zeta**2)
    pr = NlpProblem("liftoff")
    duration = pr.variable("T", lower=0.01, upper=1.4 * math.pi / omega_d, guess=0.8 * math.pi / omega_d)
    phase = Phase("stance", damped_spring(omega, zeta), ca.DM([0.0, -1.0]), ca.MX(0, 1), duration)
    dp = make().discretize(pr, phase)
    pr.constraint("liftoff", dp.final_state[0], lower=0.0, upper=0.0)
    dp.path_constraint(pr, "compressed", "compression", lower=0.0)
    pr.objective("stance_time", duration, sense="max")
    sol = pr.solve()
    assert sol.success
    expected = math.pi / omega_d
    assert sol.variables["T"][0] == pytest.approx(expected, rel=1e-6)
    final = sol.value(dp.final_state).reshape(-1)
    assert final[1] == pytest.approx(math.exp(-zeta * omega * expected), rel=1e-5)
    traj = dp.trajectory(sol, samples_per_interval=5)
    exact = -np.exp(-zeta * omega * traj["t"]) * np.sin(omega_d * traj["t"]) / omega_d
    np.testing.assert_allclose(traj["x"][:, 0], exact, atol=2e-6)
    np.testing.assert_allclose(traj["compression"], -traj["x"][:, 0])
    assert traj["xdot"].shape == traj["x"].shape


def stiff_decay() -> ca.Function:
    """y' = -L y^3 (rate 3 L y^2: 3000 1/s at y = 1, decaying), z' = y.

    Exact: y = 1/sqrt(1 + 2 L t), z = (sqrt(1 + 2 L t) - 1)/L for y(0) = 1, z(0) = 0."""
    x = ca.SX.sym("x", 2)
    lam = 1000.0
    return ca.Function(
        "stiff", [x, ca.SX.sym("p", 0)], [ca.vertcat(-lam * x[0] ** 3, x[0])], ["x", "p"], ["xdot"]
    )


def stiff_problem(transcription) -> tuple[NlpProblem, object]:
    """Free time T at which z reaches 0.02: exact T = (21^2 - 1)/2000 = 0.22 s."""
    pr = NlpProblem("stiff")
    duration = pr.variable("T", lower=0.01, upper=1.0, guess=0.2)
    phase = Phase(
        "decay", stiff_decay(), ca.DM([1.0, 0.0]), ca.MX(0, 1), duration,
        state_scale=np.array([1.0, 0.01]),
    )
    dp = transcription.discretize(pr, phase)
    pr.constraint("target", dp.final_state[1], lower=0.02, upper=0.02, scale=0.01)
    pr.objective("none", 0 * duration)
    return pr, dp


@pytest.mark.parametrize(
    "make",
    [
        pytest.param(lambda m: MultipleShooting(substeps=2, mesh=m), id="ms"),
        pytest.param(lambda m: Collocation(degree=3, mesh=m), id="radau"),
    ],
)
def test_graded_mesh_resolves_a_stiff_start(make) -> None:
    mesh = Mesh.graded(30, first_fraction=0.05, first_intervals=10)
    pr, dp = stiff_problem(make(mesh))
    sol = pr.solve()
    assert sol.success
    assert sol.variables["T"][0] == pytest.approx(0.22, rel=2e-3)
    t = sol.value(dp.node_times).reshape(-1)
    y = sol.value(dp.node_states)[0]
    np.testing.assert_allclose(y, 1 / np.sqrt(1 + 2000 * t), atol=3e-3)


def test_uniform_meshes_are_worse_on_the_stiff_start() -> None:
    """Same 30 intervals: explicit RK4 with h*rate ~ 11 at the start is unstable; Radau stays
    stable but is far less accurate than on the graded mesh."""
    graded = Mesh.graded(30, first_fraction=0.05, first_intervals=10)
    pr, _ = stiff_problem(MultipleShooting(intervals=30, substeps=2))
    sol = pr.solve(ipopt_options={"max_iter": 200})
    assert (not sol.success) or abs(sol.variables["T"][0] - 0.22) > 0.01
    errors = []
    for mesh in (Mesh.uniform(30), graded):
        pr, _ = stiff_problem(Collocation(degree=3, mesh=mesh))
        sol = pr.solve()
        assert sol.success
        errors.append(abs(sol.variables["T"][0] - 0.22))
    assert errors[1] < 0.1 * errors[0]


def test_outputs_cover_nodes_and_collocation_points() -> None:
    for scheme, interior in (("radau", 2), ("legendre", 3)):
        pr = NlpProblem("points")
        duration = pr.variable("T", lower=0.1, upper=2.0, guess=1.0)
        phase = Phase("flight", ballistic(), ca.DM([0, 0, 1, 5]), ca.MX(0, 1), duration)
        dp = Collocation(intervals=4, degree=3, scheme=scheme).discretize(pr, phase)
        assert dp.outputs("height").shape == (1, 5 + 4 * interior)
        assert dp.outputs("height", points="nodes").shape == (1, 5)
        assert dp.outputs("xdot").shape == (4, 5 + 4 * interior)
        times = pr.guess_value(dp.point_times()).reshape(-1)
        assert np.all(np.diff(times) > 0)
        # The simulated guess is exact for a ballistic phase: height at every point.
        heights = pr.guess_value(dp.outputs("height")).reshape(-1)
        np.testing.assert_allclose(heights, 5 * times - 0.5 * G * times**2, atol=1e-6)
    ms = MultipleShooting(intervals=6).discretize(NlpProblem("ms"), Phase(
        "f", ballistic(), ca.DM([0, 0, 1, 5]), ca.MX(0, 1), ca.MX(1.0)))
    with pytest.raises(ConfigError):
        ms.outputs("height", points="collocation")
    with pytest.raises(ConfigError, match="no output 'grf'"):
        ms.outputs("grf")


def test_state_guess_variants_and_parameters() -> None:
    """Dynamics with parameters (gravity as p), array and callable state guesses."""
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 1)
    fall = ca.Function("fall", [x, p], [ca.vertcat(x[1], -p[0])], ["x", "p"], ["xdot"])
    nodes = np.column_stack([np.linspace(0, 1, 7), np.ones(7)])
    for guess in (nodes, lambda s: np.array([s, 1.0])):
        pr = NlpProblem("guess")
        g = pr.variable("g", lower=1.0, upper=20.0, guess=5.0)
        phase = Phase("drop", fall, ca.DM([0.0, 0.0]), g, ca.MX(1.0), state_guess=guess)
        dp = MultipleShooting(intervals=6, substeps=1).discretize(pr, phase)
        np.testing.assert_allclose(pr.guess_of("drop.x"), nodes.T)
        pr.constraint("depth", dp.final_state[0], lower=-4.0, upper=-4.0)
        pr.objective("none", 0 * g)
        sol = pr.solve()
        assert sol.variables["g"][0] == pytest.approx(8.0, rel=1e-9)  # RK4 exact on quadratics
        dp.set_state_guess(pr, simulate=True)  # simulated at the current guess g = 5
        np.testing.assert_allclose(pr.guess_of("drop.x")[0, -1], -2.5, rtol=1e-5)
    with pytest.raises(ConfigError):
        MultipleShooting(intervals=6).discretize(NlpProblem("bad"), Phase(
            "drop", fall, ca.DM([0.0, 0.0]), ca.DM([1.0]), ca.MX(1.0), state_guess=np.zeros((3, 2))))


def test_mesh_and_transcription_validation() -> None:
    mesh = Mesh.graded(30, first_fraction=0.05, first_intervals=10)
    assert mesh.intervals == 30
    assert sum(mesh.fractions) == pytest.approx(1.0, abs=1e-12)
    assert mesh.fractions[0] == pytest.approx(0.005)
    assert mesh.breakpoints[-1] == 1.0
    geo = Mesh.geometric(5, ratio=2.0)
    assert geo.fractions[1] / geo.fractions[0] == pytest.approx(2.0)
    with pytest.raises(ConfigError):
        Mesh((0.5, 0.6))
    with pytest.raises(ConfigError):
        Mesh.graded(10, first_intervals=10)
    with pytest.raises(ConfigError):
        MultipleShooting(intervals=5, mesh=Mesh.uniform(6))
    with pytest.raises(ConfigError):
        MultipleShooting(integrator="rk45")
    with pytest.raises(ConfigError):
        Collocation(scheme="lobatto")
    assert MultipleShooting(mesh=Mesh.uniform(7)).mesh.intervals == 7


def test_collocation_coefficients_differentiate_polynomials_exactly() -> None:
    tau, c, d = collocation_coefficients(3, "radau")
    assert tau[0] == 0.0 and tau[-1] == pytest.approx(1.0)
    poly = np.poly1d([2.0, -1.0, 0.5, 3.0])  # cubic: exact in a degree-3 basis
    np.testing.assert_allclose(poly(tau) @ c, np.polyder(poly)(tau), atol=1e-12)
    assert float(poly(tau) @ d) == pytest.approx(poly(1.0))


def test_interval_hook_replaces_the_mapped_function() -> None:
    seen: list[str] = []

    def hook(fn: ca.Function) -> ca.Function:
        seen.append(fn.name())
        return fn

    pr, _ = projectile(MultipleShooting(intervals=10, interval_hook=hook))
    assert seen == ["ballistic_rk4x2"]
    assert pr.solve().success


def test_outputs_can_drop_the_start_and_end_nodes() -> None:
    pr = NlpProblem("ends")
    duration = pr.variable("T", lower=0.1, upper=2.0, guess=1.0)
    phase = Phase("flight", ballistic(), ca.DM([0, 0, 1, 5]), ca.MX(0, 1), duration)
    dp = Collocation(intervals=4, degree=3).discretize(pr, phase)
    n_all = dp.outputs("height").shape[1]
    assert dp.outputs("height", start=False).shape[1] == n_all - 1
    assert dp.outputs("height", start=False, end=False).shape[1] == n_all - 2
    times = pr.guess_value(dp.point_times(end=False)).reshape(-1)
    assert times[0] == 0.0 and times[-1] < 1.0
    dp.path_constraint(pr, "inner", "height", lower=0.0, points="nodes", start=False, end=False)
    assert pr.solve().constraints["inner"].value.size == 3


def test_map_points_with_extra_inputs_registers_a_block() -> None:
    pr = NlpProblem("map_points")
    duration = pr.variable("T", lower=0.1, upper=2.0, guess=1.0)
    offset = pr.variable("offset", 3, guess=[1.0, 2.0, 3.0])
    phase = Phase("flight", ballistic(), ca.DM([0, 0, 1, 5]), ca.MX(0, 1), duration)
    dp = Collocation(intervals=4, degree=3).discretize(pr, phase)
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 0)
    off = ca.SX.sym("off", 3)
    fn = ca.Function("shifted", [x, p, off], [ca.vertcat(x[0], 0, x[1]) + off])
    n_blocks = len(pr._blocks)
    (shifted,) = dp.map_points(fn, offset)
    assert len(pr._blocks) == n_blocks + 1
    values = pr.guess_value(shifted)
    heights = pr.guess_value(dp.outputs("height")).reshape(-1)
    np.testing.assert_allclose(values[2], heights + 3.0)
    np.testing.assert_allclose(values[1], 2.0)
    with pytest.raises(ConfigError, match="takes 3 inputs"):
        dp.map_points(fn)


def test_reporting_outputs_between_solves_does_not_rebuild_the_solver() -> None:
    pr, dp = projectile(Collocation(intervals=6, degree=3))
    first = pr.solve()
    solvers = dict(pr._solvers)
    speed = dp.outputs("xdot", points="nodes")  # reporting only
    assert first.value(speed).shape == (4, 7)
    second = pr.solve()
    assert pr._solvers == solvers
    assert second.objective == pytest.approx(first.objective, rel=1e-12)
    pr.constraint("slow_end", speed[2, -1], upper=5.0)  # now the NLP changes
    assert pr._solvers == {}
