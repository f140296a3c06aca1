"""The robustness checks of issue 8 (ljump.sim.robustness): the controller-model mass error is
what it says, bad case names are one-line errors, a pushed run is pushed and stays up, and an
approach speed error holds the run off the gait's speed."""

from __future__ import annotations

import logging

import numpy as np
import pytest

pytest.importorskip("mujoco")
pin = pytest.importorskip("pinocchio")

from ljump.errors import ConfigError  # noqa: E402


@pytest.fixture(autouse=True)
def _quiet() -> None:
    logging.getLogger("ljump.control.controller").setLevel(logging.ERROR)


def test_scaled_mass_model_scales_masses_and_inertias_and_keeps_the_com() -> None:
    from ljump.control.robot import load_pinocchio
    from ljump.sim.robustness import scaled_mass_model

    model, data = load_pinocchio()
    heavy = scaled_mass_model(model, 1.05)
    q = pin.neutral(model)
    mass = pin.computeTotalMass(model)
    assert pin.computeTotalMass(heavy) == pytest.approx(1.05 * mass, rel=1e-12)
    com = pin.centerOfMass(model, data, q).copy()
    np.testing.assert_allclose(pin.centerOfMass(heavy, heavy.createData(), q), com, atol=1e-12)
    np.testing.assert_allclose(pin.crba(heavy, heavy.createData(), q)[6:, 6:] - heavy.armature[6:] * np.eye(model.nv - 6),
                               1.05 * (pin.crba(model, data, q)[6:, 6:] - model.armature[6:] * np.eye(model.nv - 6)),
                               atol=1e-9)
    assert pin.computeTotalMass(model) == pytest.approx(mass)  # the original is untouched


def test_unknown_case_is_a_config_error() -> None:
    from ljump.sim.robustness import robustness_check

    with pytest.raises(ConfigError, match="case='somersault'"):
        robustness_check("somersault")


def test_lateral_push_moves_the_run_sideways_and_it_stays_up() -> None:
    from ljump.sim.robustness import robustness_check

    nominal = robustness_check("nominal", duration=2.0)
    pushed = robustness_check("lateral_impulse_30Ns", duration=2.0)  # 30 N s at t = 1 s
    assert pushed["case"] == "lateral_impulse_30Ns"
    assert not pushed["fell"] and pushed["completed"] and not nominal["fell"]
    assert pushed["lateral_drift"] > nominal["lateral_drift"] + 0.03, (pushed["lateral_drift"], nominal["lateral_drift"])


def test_jittered_release_repeats_per_seed_and_adds_noise_only_in_the_ground_plane() -> None:
    from ljump.sim.plans import running_gait
    from ljump.sim.robustness import jittered_release

    gait = running_gait(6.0)
    tof = gait.tof_velocity(gait.leg)
    a, b = jittered_release(gait, 7, 0.05), jittered_release(gait, 7, 0.05)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, jittered_release(gait, 8, 0.05))
    assert a[2] == tof[2] and 0.0 < np.linalg.norm(a[:2] - tof[:2]) < 0.3  # 0.3 m/s: 6 sigma
    assert np.array_equal(jittered_release(gait, 7, 0.0, offset=-0.3), tof + np.array([-0.3, 0.0, 0.0]))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_an_approach_speed_error_holds_the_run_off_the_gait_speed_where_a_release_error_fades(sign) -> None:
    """``approach_±0.3`` holds the speed aim at 6 ± 0.3 m/s; ``release_±0.3`` is released so and
    aims back at 6 m/s within two stances. Measured over 2-s runs (last half of the steps):
    6.27 against 5.74 m/s fast, 5.69 against 5.87 slow."""
    from ljump.sim.robustness import robustness_check

    tag = "plus" if sign > 0 else "minus"
    held = robustness_check(f"approach_{tag}_0.3", duration=2.0)
    faded = robustness_check(f"release_{tag}_0.3", duration=2.0)
    assert not held["fell"] and not faded["fell"]
    assert sign * (held["final_speed"] - faded["final_speed"]) > 0.1, (held["final_speed"], faded["final_speed"])


def test_a_robustness_jump_passes_its_case_and_run_up_count_to_simulate_jump(monkeypatch) -> None:
    """``robustness_check(..., runup_early=N, steps_before=M)`` runs the jump after M running
    stances with the board calibrated N stances later, with the case's release and approach speed error; a bad count is a one-line
    error before any simulation."""
    from types import SimpleNamespace

    from ljump.sim import robustness
    from ljump.sim.plans import running_gait

    calls = []

    def fake_jump(speed, **kwargs):
        calls.append(kwargs)
        return None, {"fell": False}

    monkeypatch.setattr(robustness, "simulate_jump", fake_jump)
    gait = running_gait(6.0)
    setup = SimpleNamespace(gait=gait)
    doc = robustness.robustness_check("approach_minus_0.3", jump=setup, gap=1.5, runup_early=1, steps_before=7)
    assert doc["case"] == "approach_minus_0.3" and len(calls) == 1
    kw = calls[0]
    assert kw["runup_early"] == 1 and kw["steps_before"] == 7 and kw["gap"] == 1.5 and kw["setup"] is setup
    assert kw["settings"].approach_speed_error == -0.3
    assert np.allclose(kw["release_velocity"], gait.tof_velocity(gait.leg) + np.array([-0.3, 0.0, 0.0]))
    robustness.robustness_check("nominal", jump=setup, gap=1.5)
    assert calls[1]["runup_early"] == 0 and calls[1]["steps_before"] == 6  # the library's default: the six-stance board

    from ljump.sim.jump import check_runup_early

    for bad in (-1, 1.5, True):
        with pytest.raises(ConfigError, match=f"runup_early={bad!r} is not allowed"):
            check_runup_early(bad)
