"""The public Python API of ljump: everything a study script needs, in one place.

Every name here is also available as ``ljump.<name>`` (loaded on first use, so ``import ljump``
stays cheap). Units are SI throughout: m, s, N, rad, positions in the world frame.

The flow (each stage returns a typed, frozen value)::

    import ljump

    cfg = ljump.load_config(overrides=["thrust.max_vertical_grf=3500"])   # Config
    gait = ljump.solve_gait(6.0, cfg)                                      # Gait
    thrust = ljump.build_thrust(cfg, gait)                                 # StepProblem
    thrust.add_constraint("knee_room", lambda q: q.leg_length, at="path", lower=0.8)
    sol = thrust.solve()                                                   # StepSolution
    print(sol.terms["knee_room"])         # TermReport: value, bounds, active, multiplier, ...

or the whole pipeline (gait, thrust, landing, adaptive re-simulation) with extra terms as
*hooks*::

    result = ljump.optimize(6.0, cfg, thrust_hooks=[
        ljump.constraint("knee_room", lambda q: q.leg_length, at="path", lower=0.8)])
    ljump.save_figures(result, "out/")

A term function receives a :class:`~ljump.jump.step.Quantities` view ``q`` of ONE point
(``q.grf``, ``q.com_position``, ... see :data:`QUANTITIES`) and returns a CasADi expression
(scalar or column vector). ``at`` says where it holds (:data:`LOCATIONS`): ``"path"`` (every
stance point), ``"touchdown"``, ``"liftoff"`` or ``"flight"`` (sampled ballistic flight after
liftoff). Mistakes (wrong shape, duplicate name, no dependence on the step, NaN at the initial
guess, unknown ``at`` or quantity) raise :class:`~ljump.errors.ConfigError` naming the term.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ljump.config import Config, config_from_dict, explicit_keys, load_config, to_dict, with_explicit_keys
from ljump.errors import ConfigError

if TYPE_CHECKING:  # heavy modules (CasADi) load only when a function needs them
    from ljump.gait.running import Gait
    from ljump.jump.pipeline import JumpResult
    from ljump.jump.plan import JumpPlan
    from ljump.jump.step import Quantities, StepProblem, StepSolution

#: a pipeline hook: called with the built step problem, adds terms to it.
StepHook = Callable[["StepProblem"], None]
#: a term function: one point's quantities -> CasADi expression.
TermFunction = Callable[["Quantities"], Any]

# the public names are listed once, in ljump/__init__.py (which resolves them lazily)
from ljump import _API_NAMES  # noqa: E402

__all__ = list(_API_NAMES)

#: names resolved lazily from the modules that own them (they import CasADi).
_LAZY = {
    "QUANTITIES": "ljump.jump.step", "LOCATIONS": "ljump.jump.step",
    "StepProblem": "ljump.jump.step", "StepSolution": "ljump.jump.step",
    "TermReport": "ljump.jump.step", "Quantities": "ljump.jump.step",
    "JumpResult": "ljump.jump.pipeline",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ljump.api' has no attribute {name!r}")


# -- configuration ----------------------------------------------------------------------------
def update_config(config: Config, values: Mapping[str, Any]) -> Config:
    """A copy of ``config`` with dotted keys changed, validated like YAML.

    ``update_config(cfg, {"thrust.terms.friction_cone.mu": 0.6, "transcription.intervals": 20})``;
    an unknown key or a value out of range raises ConfigError naming the key.
    (For one field, ``dataclasses.replace`` works too but skips validation.) The keys changed
    here join ``config``'s :func:`ljump.config.explicit_keys`: a layer with its own defaults
    (the humanoid's) keeps them even where they equal the default config's.
    """
    data = to_dict(config)
    for key, value in values.items():
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.get(part)
            if not isinstance(child, dict):
                raise ConfigError(f"unknown key {key!r}: {part!r} is not a section")
            node = child
        if parts[-1] not in node:
            raise ConfigError(f"unknown key {key!r}: allowed keys at {'.'.join(parts[:-1])} "
                              f"are {', '.join(sorted(node))}")
        node[parts[-1]] = list(value) if isinstance(value, tuple) else value
    return with_explicit_keys(config_from_dict(data), [*explicit_keys(config), *values])


def config_value(config: Config, key: str) -> Any:
    """The value at a dotted key, e.g. ``config_value(cfg, "thrust.max_vertical_grf")``."""
    node: Any = config
    for part in key.split("."):
        if not hasattr(node, part):
            raise ConfigError(f"unknown key {key!r}")
        node = getattr(node, part)
    return node


def _config(config: Config | None) -> Config:
    return load_config() if config is None else config


# -- stages -----------------------------------------------------------------------------------
def solve_gait(speed: float, config: Config | None = None) -> Gait:
    """The periodic 3D-SLIP running gait at forward ``speed`` [m/s] (``config.gait``).

    Raises ConfigError for a speed without a periodic gait (the fold, DESIGN section 4).
    """
    from ljump.gait.running import solve_gait as _solve

    cfg = _config(config)
    return _solve(speed, cfg.gait, cfg.model)


def make_transcription(config: Config | None = None, method: str | None = None) -> Any:
    """The stance transcription of ``config.transcription`` (``method``: "collocation" or
    "multiple_shooting" overrides ``transcription.method``)."""
    from ljump.jump.pipeline import make_transcription as _make

    if method not in (None, "collocation", "multiple_shooting"):
        raise ConfigError(f"method={method!r} is not allowed: one of 'collocation', "
                          "'multiple_shooting'")
    return _make(_config(config).transcription, method)


def build_thrust(config: Config, gait: Gait, *, method: str | None = None,
                 hooks: Iterable[StepHook] = ()) -> StepProblem:
    """The thrust-step problem: Table III terms, ``thrust.terms`` from the config, then
    ``hooks``. Add more terms with ``problem.add_constraint`` / ``add_objective``, then
    ``problem.solve()``. Objective: the Fig. 4 span estimate [m] ("span", maximized)."""
    from ljump.jump.pipeline import build_thrust as _build

    return _build(gait, config, make_transcription(config, method), tuple(hooks))


def apex_after(solution: StepSolution, problem: StepProblem) -> tuple[Any, Any]:
    """Top of flight after a solved step [m, m/s], from its adaptive re-simulation (the start
    of the landing step after a thrust)."""
    from ljump.jump.pipeline import apex_after as _apex
    from ljump.jump.pipeline import resimulate

    return _apex(resimulate(solution, problem.spec, problem.params), problem.params.g)


def build_landing(config: Config, gait: Gait, apex_position: Any, apex_velocity: Any, *,
                  method: str | None = None, hooks: Iterable[StepHook] = ()) -> StepProblem:
    """The landing-step problem from the apex after the thrust (see :func:`apex_after`) back
    to the gait's TOF: Section III-B terms, ``landing.terms``, then ``hooks``."""
    from ljump.jump.pipeline import build_landing as _build

    return _build(apex_position, apex_velocity, gait, config, make_transcription(config, method),
                  tuple(hooks))


def optimize(speed: float, config: Config | None = None, *, transcription: str | None = None,
             gait: Gait | None = None, thrust_hooks: Iterable[StepHook] = (),
             landing_hooks: Iterable[StepHook] = (),
             warm_start: JumpResult | None = None) -> JumpResult:
    """The whole jump at approach ``speed`` [m/s]: gait, thrust, landing, each step checked
    against an adaptive re-simulation (what ``ljump optimize`` runs).

    ``thrust_hooks`` / ``landing_hooks`` add user terms (see :func:`constraint`);
    ``warm_start`` is a neighbouring result. Raises InfeasibleError / SolverError (naming the
    step and the violated terms) when a step does not converge. ``result.span`` has the Fig. 4
    span [m]; ``result.thrust.terms`` every named term.
    """
    from ljump.jump.pipeline import optimize_jump

    return optimize_jump(speed, _config(config), transcription=transcription, gait=gait,
                         thrust_hooks=tuple(thrust_hooks), landing_hooks=tuple(landing_hooks),
                         warm_start=warm_start)


# -- terms as hooks ---------------------------------------------------------------------------
def constraint(name: str, fn: TermFunction, *, at: str, lower: float = -math.inf,
               upper: float = math.inf, scale: float = 1.0,
               interior_only: bool = False) -> StepHook:
    """A hook adding ``lower <= fn(q) <= upper`` (see ``StepProblem.add_constraint``).

    ``scale`` [unit of fn] divides the constraint inside the NLP (1e3 for forces in N);
    ``interior_only`` skips the first and last path points.
    """

    def hook(problem: StepProblem) -> None:
        problem.add_constraint(name, fn, at=at, lower=lower, upper=upper, scale=scale,
                               interior_only=interior_only)

    hook.__name__ = f"constraint_{name}"
    return hook


def objective(name: str, fn: TermFunction, *, at: str, weight: float = 1.0,
              sense: str = "min") -> StepHook:
    """A hook adding the objective term ``weight * fn(q)`` (path/flight: summed over points).

    The step's own objective (span or TOF error) stays; this term is added to it.
    """

    def hook(problem: StepProblem) -> None:
        problem.add_objective(name, fn, at=at, weight=weight, sense=sense)

    hook.__name__ = f"objective_{name}"
    return hook


def friction_cone(mu: float, *, force: str = "spring") -> StepHook:
    """A hook adding ``friction_cone``: ||F_xy|| <= mu F_z over the stance (force "spring":
    f_s r_hat, or "total": the GRF with its passive impact). YAML: ``thrust.terms.friction_cone``."""
    from ljump.jump.builtin_terms import add_friction_cone

    return lambda problem: add_friction_cone(problem, mu, force=force)


def max_horizontal_force(limit: float, *, force: str = "spring") -> StepHook:
    """A hook adding ``max_horizontal_grf``: ||F_xy|| <= ``limit`` [N] over the stance."""
    from ljump.jump.builtin_terms import add_max_horizontal_grf

    return lambda problem: add_max_horizontal_grf(problem, limit, force=force)


def takeoff_angle_range(lower: float | None = None, upper: float | None = None) -> StepHook:
    """A hook adding ``takeoff_angle``: lower <= gamma_LO <= upper [rad] at liftoff.
    YAML: ``thrust.min_takeoff_angle`` / ``thrust.max_takeoff_angle``."""
    from ljump.jump.builtin_terms import add_takeoff_angle_range

    return lambda problem: add_takeoff_angle_range(problem, lower, upper)


def board(x: float, half_width: float = 0.0) -> StepHook:
    """A hook adding ``board``: the stance foot at world x [m] (within ``half_width`` [m])."""
    from ljump.jump.builtin_terms import add_board

    return lambda problem: add_board(problem, x, half_width)


def obstacle_clearance(x_start: float, x_end: float, min_com_height: float) -> StepHook:
    """A hook adding ``obstacle_clearance``: CoM height >= ``min_com_height`` [m] while the
    CoM passes world x in [x_start, x_end] [m] in the flight after liftoff."""
    from ljump.jump.builtin_terms import add_obstacle_clearance

    return lambda problem: add_obstacle_clearance(problem, x_start, x_end, min_com_height)


# -- results ----------------------------------------------------------------------------------
def build_plan(result: JumpResult, *, steps_before: int = 2, steps_after: int = 2) -> JumpPlan:
    """One continuous CoM reference (run, thrust, flight, landing, run) with foot placements
    and contact schedule; ``plan.at(t)``, ``plan.to_npz(path)``."""
    from ljump.jump.plan import build_plan as _build

    return _build(result, steps_before=steps_before, steps_after=steps_after)


def save_figures(result: JumpResult, out_dir: str | Path) -> list[Path]:
    """Write Figs 5-7 (fig5_sagittal.png, fig6_velocity.png, fig7_constraints.png) to
    ``out_dir`` as ``ljump optimize --out`` does; returns the paths."""
    from ljump.plots import save_figures as _save

    cfg = result.config
    bounds = {"min_com_height": cfg.thrust.min_com_height,
              "max_liftoff_leg_length": cfg.thrust.max_liftoff_leg_length,
              "min_touchdown_leg_length": cfg.landing.min_touchdown_leg_length,
              "max_vertical_grf": cfg.thrust.max_vertical_grf,
              "grf_limit": cfg.thrust.grf_limit}
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return _save(build_plan(result), bounds, out_dir)


def format_report(result: JumpResult) -> str:
    """The ``ljump optimize`` text report (Table IV, spans, terms, sensitivities)."""
    from ljump.jump.report import format_report as _fmt

    return _fmt(result)


def result_dict(result: JumpResult) -> dict[str, Any]:
    """The result.json document (DESIGN section 8) as plain dicts."""
    from ljump.jump.report import result_dict as _doc

    return _doc(result)


def format_terms(solution: StepSolution, names: Iterable[str] | None = None) -> str:
    """A table of a step's named terms: value, bounds, active (*), multiplier, and
    d objective / d bound for active constraints."""
    rows = [f"{'term':34s} {'at':9s} {'value':>12s} {'lower':>10s} {'upper':>10s} "
            f"{'multiplier':>11s} {'d obj/d bound':>13s}"]
    wanted = list(solution.terms) if names is None else list(names)
    for name in wanted:
        if name not in solution.terms:
            raise ConfigError(f"term {name!r} is not in the {solution.name} solution; terms: "
                              f"{', '.join(solution.terms)}")
        t = solution.terms[name]
        mark = "*" if t.active else " "
        rows.append(f"{mark}{name:33s} {t.at:9s} {t.value:12.5g} {_b(t.lower):>10s} "
                    f"{_b(t.upper):>10s} {t.multiplier:11.4g} {t.sensitivity:13.4g}")
    return "\n".join(rows)


def _b(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{x:.5g}"
