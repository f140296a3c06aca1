"""Optional built-in terms a config can switch on (``thrust.terms`` / ``landing.terms``).

Each ``add_*`` function adds one named term to a :class:`~ljump.jump.step.StepProblem` through
the public ``add_constraint`` verb, exactly as a user would; :func:`add_builtin_terms` adds
every term a :class:`ljump.config.StepTermsConfig` switches on. The pipeline
(:func:`ljump.jump.pipeline.build_thrust` / ``build_landing``) calls it right after the
Table III terms, so ``--set thrust.terms.friction_cone.mu=0.8`` works from the CLI, sweeps and
Python alike.

Force terms take ``force="spring"`` (default: the leg-spring force f_s r_hat, ``q.spring_grf``,
the actuated part the controller shapes) or ``force="total"`` (``q.grf`` = m1 (a1 - g) +
m2 (a2 - g), including the passive foot-plant impact of m2). At touchdown the damper stops m2
from the CoM velocity, so that impact points along the touchdown velocity, which the step
parameters barely change: at the 6 m/s optimum its ||F_xy|| / F_z peaks near 2.4 (11 kN
horizontally), and with a total-force cone of mu = 1.2 IPOPT finds no solution (mu = 3 is
inactive). This mirrors the choice ``thrust.grf_limit`` makes for the vertical bound (DESIGN
section 5).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import casadi as ca

from ljump.errors import ConfigError
from ljump.jump.step import Quantities, StepProblem

#: smoothing of the horizontal-force norm [N]: sqrt(Fx^2 + Fy^2 + eps^2) - eps is smooth at
#: zero force (touchdown, liftoff) and differs from ||F_xy|| by less than eps.
FORCE_SMOOTHING = 1.0

#: the force each force term can bound: name -> f(q) giving a 3-vector [N].
FORCES: dict[str, Callable[[Quantities], Any]] = {
    "spring": lambda q: q.spring_grf,
    "total": lambda q: q.grf,
}

#: names of the terms :func:`add_builtin_terms` can add.
BUILTIN_NAMES = ("friction_cone", "max_horizontal_grf", "board", "obstacle_clearance",
                 "obstacle_clearance_after_liftoff", "takeoff_angle")


def _force(name: str, force: str) -> Callable[[Quantities], Any]:
    if force not in FORCES:
        raise ConfigError(f"term {name!r}: force={force!r} is not allowed: one of "
                          f"{', '.join(map(repr, FORCES))}")
    return FORCES[force]


def horizontal_norm(f: Any, smoothing: float = FORCE_SMOOTHING) -> Any:
    """Smooth ||f_xy|| of a force 3-vector [N] (below the exact norm by less than
    ``smoothing``, and differentiable at zero force)."""
    return ca.sqrt(f[0] ** 2 + f[1] ** 2 + smoothing ** 2) - smoothing


def add_friction_cone(problem: StepProblem, mu: float, *, force: str = "spring",
                      name: str = "friction_cone") -> None:
    """Coulomb cone over the stance: mu F_z - ||F_xy|| >= 0 [N] at every interior point,
    for the ``force`` "spring" (f_s r_hat) or "total" (the GRF).

    Written as a margin in newtons rather than the ratio ||F_xy|| / F_z, which is 0/0 at
    touchdown and liftoff; the margin also excludes F_z < 0 (a pulling foot). The end points
    are left out: at touchdown the GRF is zero by construction (a zero row would make the NLP
    degenerate) and at liftoff the spring force is zero.
    """
    if not (isinstance(mu, (int, float)) and 0.0 < mu < math.inf):
        raise ConfigError(f"term {name!r}: mu={mu!r} is not allowed: expected a positive number")
    signal = _force(name, force)

    def margin(q: Quantities) -> Any:
        f = signal(q)
        return mu * f[2] - horizontal_norm(f)

    problem.add_constraint(name, margin, at="path", lower=0.0, scale=1e3, interior_only=True)


def add_max_horizontal_grf(problem: StepProblem, limit: float, *, force: str = "spring",
                           name: str = "max_horizontal_grf") -> None:
    """||F_xy|| <= ``limit`` [N] at every stance point, for ``force`` "spring" or "total"."""
    if not (isinstance(limit, (int, float)) and 0.0 <= limit < math.inf):
        raise ConfigError(f"term {name!r}: limit={limit!r} is not allowed: expected a "
                          "non-negative number [N]")
    signal = _force(name, force)
    problem.add_constraint(name, lambda q: horizontal_norm(signal(q)), at="path",
                           upper=float(limit), scale=1e3)


def add_takeoff_angle_range(problem: StepProblem, lower: float | None = None,
                            upper: float | None = None, *, name: str = "takeoff_angle") -> None:
    """lower <= gamma_LO <= upper [rad]: angle of the CoM velocity above the horizontal at
    liftoff. From YAML this is ``thrust.min_takeoff_angle`` / ``max_takeoff_angle`` (added
    by :func:`ljump.jump.terms.add_thrust_terms` with the same function)."""
    from ljump.jump.terms import takeoff_angle

    lo = -math.inf if lower is None else float(lower)
    hi = math.inf if upper is None else float(upper)
    if not (math.isfinite(lo) or math.isfinite(hi)):
        raise ConfigError(f"term {name!r}: give a lower or an upper takeoff angle [rad]")
    problem.add_constraint(name, takeoff_angle, at="liftoff", lower=lo, upper=hi)


def add_board(problem: StepProblem, x: float, half_width: float = 0.0, *,
              name: str = "board") -> None:
    """The stance foot on a board: x - half_width <= foot x <= x + half_width [m, world].

    The step starts from a fixed top of flight, so the board is met by the touchdown
    parameters (theta, phi, l_td set the flight time and the foot's offset from the CoM).
    """
    if not (isinstance(half_width, (int, float)) and 0.0 <= half_width < math.inf):
        raise ConfigError(f"term {name!r}: half_width={half_width!r} is not allowed: expected "
                          "a non-negative number [m]")
    problem.add_constraint(name, lambda q: q.foot_position[0], at="touchdown",
                           lower=float(x) - half_width, upper=float(x) + half_width)


def com_height_at_x(q: Quantities, x: float, g: float) -> Any:
    """CoM height [m] of the ballistic flight from the liftoff state in ``q`` when the CoM
    passes world x = ``x`` [m] (needs v_x > 0; valid for x after the liftoff x)."""
    p, v = q.com_position, q.com_velocity
    t = (x - p[0]) / v[0]
    return p[2] + v[2] * t - 0.5 * g * t ** 2


def add_obstacle_clearance(problem: StepProblem, x_start: float, x_end: float,
                           min_com_height: float, *, name: str = "obstacle_clearance") -> None:
    """CoM height >= ``min_com_height`` [m] while the CoM x is in [x_start, x_end] [m, world]
    during the flight after liftoff.

    The flight is a parabola z(x) in x; on an interval a concave parabola is lowest at an end
    point, so the exact condition is the two smooth constraints z(x_start) >= h and
    z(x_end) >= h, evaluated in closed form at liftoff (no sampling: nothing can slip between
    flight samples). A second term ``<name>_after_liftoff`` keeps the liftoff x before
    x_start, where the parabola is the real CoM path. The thrust flight ends at the next
    touchdown height; an ``h`` above it also keeps the obstacle inside the flight.
    """
    if not x_start <= x_end:
        raise ConfigError(f"term {name!r}: x_start={x_start} exceeds x_end={x_end}")
    g = problem.params.g
    problem.add_constraint(name, lambda q: ca.vertcat(com_height_at_x(q, x_start, g),
                                                      com_height_at_x(q, x_end, g)),
                           at="liftoff", lower=float(min_com_height))
    problem.add_constraint(f"{name}_after_liftoff", lambda q: x_start - q.com_position[0],
                           at="liftoff", lower=0.0)


def add_builtin_terms(problem: StepProblem, terms: Any) -> list[str]:
    """Add every term a :class:`ljump.config.StepTermsConfig` switches on; return their names."""
    added: list[str] = []
    if terms.friction_cone.mu is not None:
        add_friction_cone(problem, terms.friction_cone.mu, force=terms.friction_cone.force)
        added.append("friction_cone")
    if terms.max_horizontal_grf.limit is not None:
        add_max_horizontal_grf(problem, terms.max_horizontal_grf.limit,
                               force=terms.max_horizontal_grf.force)
        added.append("max_horizontal_grf")
    if terms.board.x is not None:
        add_board(problem, terms.board.x, terms.board.half_width)
        added.append("board")
    ob = terms.obstacle
    if ob.x_start is not None:
        add_obstacle_clearance(problem, ob.x_start, ob.x_end, ob.min_com_height)
        added += ["obstacle_clearance", "obstacle_clearance_after_liftoff"]
    return added


def builtin_hook(terms: Any) -> Callable[[StepProblem], None]:
    """A pipeline hook (``problem -> None``) that adds the terms ``terms`` switches on."""

    def hook(problem: StepProblem) -> None:
        add_builtin_terms(problem, terms)

    return hook
