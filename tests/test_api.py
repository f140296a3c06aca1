"""The public API (ljump/api.py): lazy import, config helpers, user-term errors, hooks, reports."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import casadi as ca
import pytest

import ljump
from ljump.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
FAST = {"transcription.intervals": 12, "transcription.graded_intervals": 4}


@pytest.fixture(scope="module")
def cfg() -> ljump.Config:
    return ljump.update_config(ljump.load_config(), FAST)


@pytest.fixture(scope="module")
def gait(cfg: ljump.Config) -> Any:
    return ljump.solve_gait(6.0, cfg)


@pytest.fixture()
def thrust(cfg: ljump.Config, gait: Any) -> ljump.StepProblem:
    return ljump.build_thrust(cfg, gait)


# -- import and names -------------------------------------------------------------------------
def test_import_ljump_is_cheap_and_names_resolve() -> None:
    code = ("import sys, ljump\n"
            "heavy = [m for m in ('casadi', 'numpy', 'yaml', 'mujoco', 'pinocchio') "
            "if m in sys.modules]\n"
            "assert not heavy, heavy\n"
            "ljump.load_config\n"
            "assert 'casadi' not in sys.modules, 'config loading must not import casadi'\n"
            "ljump.QUANTITIES\n"
            "assert 'casadi' in sys.modules\n")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_every_api_name_is_public_and_documented() -> None:
    import ljump.api as api

    assert sorted(api.__all__) == sorted(ljump._API_NAMES)
    for name in api.__all__:
        obj = getattr(ljump, name)
        assert obj is getattr(api, name)
        if callable(obj) and not isinstance(obj, type):
            assert obj.__doc__ and len(obj.__doc__) > 20, f"{name} has no docstring"
    with pytest.raises(AttributeError):
        ljump.no_such_name  # noqa: B018
    assert "optimize" in dir(ljump)


def test_quantities_document_units() -> None:
    for name, text in ljump.QUANTITIES.items():
        assert "[" in text and "]" in text, f"{name}: no unit in {text!r}"
    assert set(ljump.LOCATIONS) == {"path", "touchdown", "liftoff", "flight"}


# -- configuration ----------------------------------------------------------------------------
def test_update_config_validates_and_copies() -> None:
    base = ljump.load_config()
    new = ljump.update_config(base, {"thrust.terms.friction_cone.mu": 0.6,
                                     "thrust.bounds.l_td": (0.7, 0.95)})
    assert new.thrust.terms.friction_cone.mu == 0.6
    assert new.thrust.bounds.l_td == (0.7, 0.95)
    assert base.thrust.terms.friction_cone.mu is None  # the original is untouched
    assert ljump.config_value(new, "thrust.terms.friction_cone.mu") == 0.6
    with pytest.raises(ConfigError, match="thrust.terms.friction_cone.muu"):
        ljump.update_config(base, {"thrust.terms.friction_cone.muu": 1.0})
    with pytest.raises(ConfigError, match="'nope' is not a section"):
        ljump.update_config(base, {"thrust.nope.x": 1.0})
    with pytest.raises(ConfigError, match=r"thrust.terms.friction_cone.mu=-1"):
        ljump.update_config(base, {"thrust.terms.friction_cone.mu": -1})
    with pytest.raises(ConfigError, match="unknown key 'thrust.nothing'"):
        ljump.config_value(base, "thrust.nothing")


@pytest.mark.parametrize("overrides, fragment", [
    (["thrust.terms.obstacle.x_start=2.0"], "thrust.terms.obstacle: x_start, x_end and"),
    (["landing.terms.obstacle.x_start=3", "landing.terms.obstacle.x_end=2",
      "landing.terms.obstacle.min_com_height=1"], "x_start=3.0 exceeds x_end=2.0"),
    (["thrust.terms.friction_cone.force=wet"], "one of 'spring', 'total'"),
    (["thrust.terms.board.half_width=-0.1"], "thrust.terms.board.half_width=-0.1"),
    (["thrust.terms.max_horizontal_grf=500"], "thrust.terms.max_horizontal_grf"),
])
def test_yaml_terms_are_validated(overrides: list[str], fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        ljump.load_config(overrides=overrides)
    assert fragment in str(info.value)


def test_cli_set_rejects_bad_term_value_with_one_line() -> None:
    res = subprocess.run([sys.executable, "-m", "ljump.cli", "optimize", "--speed", "6",
                          "--set", "thrust.terms.friction_cone.mu=slippery"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert res.stderr.startswith("error: thrust.terms.friction_cone.mu='slippery'")
    assert "Traceback" not in res.stderr


def test_yaml_terms_reach_the_problem(cfg: ljump.Config, gait: Any) -> None:
    on = ljump.update_config(cfg, {"thrust.terms.friction_cone.mu": 0.5,
                                   "thrust.terms.max_horizontal_grf.limit": 900.0,
                                   "thrust.terms.board.x": 1.5,
                                   "thrust.terms.obstacle.x_start": 2.6,
                                   "thrust.terms.obstacle.x_end": 3.0,
                                   "thrust.terms.obstacle.min_com_height": 1.2,
                                   "landing.terms.friction_cone.mu": 0.9})
    problem = ljump.build_thrust(on, gait)
    terms = problem.terms
    for name in ("friction_cone", "max_horizontal_grf", "board", "obstacle_clearance",
                 "obstacle_clearance_after_liftoff"):
        assert name in terms
    assert terms["board"].lower == terms["board"].upper == 1.5
    assert terms["max_horizontal_grf"].upper == 900.0
    assert "friction_cone" not in ljump.build_thrust(cfg, gait).terms


# -- user-term mistakes: one clear line naming the term ---------------------------------------
@pytest.mark.parametrize("name, fn, at, fragment", [
    ("wrong_shape", lambda q: ca.repmat(q.com_position, 1, 2), "liftoff",
     "returned shape 3x2"),
    ("constant", lambda q: q.com_position[2] * 0 + 1.0, "path",
     "does not depend on any decision variable"),
    ("start_only", lambda q: ca.MX(3.0), "liftoff", "does not depend on any decision variable"),
    ("flight_force", lambda q: q.grf[2], "flight", "does not depend on any decision variable"),
    ("not_a_number", lambda q: ca.sqrt(q.com_position[2] - 5.0), "path",
     "evaluates to NaN/inf at the initial guess"),
    ("inf_value", lambda q: 1.0 / q.spring_force, "touchdown",  # f_s = 0 at touchdown
     "NaN/inf"),
    ("bad_phase", lambda q: q.leg_length, "stance",
     "at='stance' is not allowed: expected one of path, touchdown, liftoff, flight"),
    ("bad_quantity", lambda q: q.knee_angle, "path",
     "quantity 'knee_angle' is not available at 'path'"),
    ("python_float", lambda q: 1.0, "path", "returned a constant 1.0"),
    ("python_list", lambda q: [q.leg_length], "path", "returned list"),
    ("bad_arithmetic", lambda q: q.com_position + ca.DM([1.0, 2.0]), "liftoff", "term"),
    ("not_callable", 3.0, "path", "expected a function"),
])
def test_user_term_mistakes_name_the_term(thrust: ljump.StepProblem, name: str, fn: Any,
                                          at: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        thrust.add_constraint(name, fn, at=at, upper=1.0)
    msg = str(info.value)
    assert f"term {name!r}" in msg
    assert fragment in msg
    assert "\n" not in msg
    assert name not in thrust.terms  # nothing half-added


def test_duplicate_and_bad_arguments_name_the_term(thrust: ljump.StepProblem) -> None:
    with pytest.raises(ConfigError, match="term 'min_com_height' already exists in the thrust"):
        thrust.add_constraint("min_com_height", lambda q: q.leg_length, at="path", upper=2.0)
    thrust.add_constraint("mine", lambda q: q.leg_length, at="liftoff", upper=2.0)
    with pytest.raises(ConfigError, match="term 'mine' already exists"):
        thrust.add_objective("mine", lambda q: q.leg_length, at="liftoff")
    with pytest.raises(ConfigError, match="term 'theta' already exists"):  # a variable name
        thrust.add_constraint("theta", lambda q: q.theta, at="liftoff", upper=1.0)
    with pytest.raises(ConfigError, match="term 'x': lower=2.0 exceeds upper=1.0"):
        thrust.add_constraint("x", lambda q: q.leg_length, at="liftoff", lower=2.0, upper=1.0)
    with pytest.raises(ConfigError, match="term 'x': lower=nan"):
        thrust.add_constraint("x", lambda q: q.leg_length, at="liftoff", lower=math.nan)
    with pytest.raises(ConfigError, match="term 'x': scale=0"):
        thrust.add_constraint("x", lambda q: q.leg_length, at="liftoff", upper=1.0, scale=0)
    with pytest.raises(ConfigError, match="term 'x': sense='biggest'"):
        thrust.add_objective("x", lambda q: q.leg_length, at="liftoff", sense="biggest")
    with pytest.raises(ConfigError, match="term 'x': an objective must be scalar"):
        thrust.add_objective("x", lambda q: q.com_position, at="liftoff")
    with pytest.raises(ConfigError, match="term '': |term name ''"):
        thrust.add_constraint("", lambda q: q.leg_length, at="liftoff", upper=1.0)


def test_flight_view_has_leg_length_and_zero_forces(thrust: ljump.StepProblem) -> None:
    thrust.add_constraint("flight_leg", lambda q: q.leg_length, at="flight", upper=5.0)
    guess = thrust.nlp.guess_value(thrust._term_exprs["flight_leg"])
    assert guess.size == 24
    # the leg length grows along the flight, from the liftoff leg length
    assert float(guess.reshape(-1)[-1]) > float(guess.reshape(-1)[0]) > 0.8
    zero = thrust.quantities("flight")["grf"]
    assert float(ca.DM(zero).full().max()) == 0.0


# -- hooks, set_bounds, reports ---------------------------------------------------------------
def test_hooks_add_named_terms(cfg: ljump.Config, gait: Any) -> None:
    hooks = [ljump.constraint("lean", lambda q: q.theta, at="touchdown", upper=0.6),
             ljump.objective("short_stance", lambda q: q.stance_time, at="liftoff",
                             weight=0.1),
             ljump.friction_cone(0.7), ljump.max_horizontal_force(800.0, force="total"),
             ljump.board(1.5, 0.05), ljump.obstacle_clearance(2.5, 2.8, 1.1),
             ljump.takeoff_angle_range(0.2, 0.6)]
    problem = ljump.build_thrust(cfg, gait, hooks=hooks)
    terms = problem.terms
    assert terms["lean"].upper == 0.6 and terms["lean"].at == "touchdown"
    assert terms["short_stance"].kind == "objective" and terms["short_stance"].weight == 0.1
    assert terms["board"].lower == pytest.approx(1.45) and terms["board"].upper == 1.55
    assert terms["takeoff_angle"].lower == 0.2 and terms["takeoff_angle"].upper == 0.6
    assert terms["friction_cone"].interior_only and terms["friction_cone"].lower == 0.0
    with pytest.raises(ConfigError, match="term 'friction_cone': force='wet'"):
        ljump.build_thrust(cfg, gait, hooks=[ljump.friction_cone(0.5, force="wet")])
    with pytest.raises(ConfigError, match="term 'takeoff_angle': give a lower or an upper"):
        ljump.build_thrust(cfg, gait, hooks=[ljump.takeoff_angle_range()])


def test_set_bounds_updates_reported_bounds(thrust: ljump.StepProblem) -> None:
    thrust.set_bounds("max_vertical_grf", upper=3500.0)
    assert thrust.terms["max_vertical_grf"].upper == 3500.0
    thrust.set_bounds("l_td", upper=0.95)
    assert thrust.spec.bounds.l_td == (0.7, 0.95)
    with pytest.raises(ConfigError):
        thrust.set_bounds("no_such_term", upper=1.0)


def test_format_terms_rejects_unknown_name(cfg: ljump.Config, gait: Any) -> None:
    sol = ljump.build_thrust(cfg, gait).solve()
    assert sol.success
    table = ljump.format_terms(sol, ["span", "max_vertical_grf"])
    assert "*max_vertical_grf" in table and "span" in table
    with pytest.raises(ConfigError, match="term 'nope' is not in the thrust solution"):
        ljump.format_terms(sol, ["nope"])
    with pytest.raises(ConfigError, match="method='direct'"):
        ljump.make_transcription(cfg, "direct")
