"""Steady-state 3D-SLIP running gait: existence over 3-8 m/s, periodicity, physical sanity.

The periodicity check re-simulates every gait here, independently of ljump.gait.verify,
with the templates' closed-form flights and the adaptive Radau stance of ljump.integrate.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from ljump.gait.running import CONTRACT_KEYS, Gait, solve_gait
from ljump.gait.settings import GaitSettings
from ljump.integrate import simulate_stance
from ljump.templates.params import ModelParams
from ljump.templates.slip3d import slip3d_stance
from ljump.templates.touchdown import tof_to_touchdown, touchdown_state

PARAMS = ModelParams()
SETTINGS = GaitSettings()
SPEEDS = tuple(3.0 + 0.5 * i for i in range(11))  # 3.0, 3.5, ..., 8.0 m/s


@pytest.fixture(scope="module")
def gaits() -> dict[float, Gait]:
    """Gaits at every speed, each warm-started from the previous one (as a sweep would)."""
    out: dict[float, Gait] = {}
    prev = None
    for v in SPEEDS:
        prev = solve_gait(v, SETTINGS, PARAMS, warm_start=prev)
        out[v] = prev
    return out


@pytest.fixture(scope="module")
def resims(gaits: dict[float, Gait]) -> dict[float, dict[str, np.ndarray]]:
    """The independent re-simulation of every gait's step."""
    return {v: _resimulate(g) for v, g in gaits.items()}


def _resimulate(gait: Gait) -> dict[str, np.ndarray]:
    """Independent TOF -> TD -> Radau stance -> LO -> apex of a gait's step."""
    stance = slip3d_stance(PARAMS)
    td = tof_to_touchdown(np.array(gait.tof_position), np.array(gait.tof_velocity), gait.theta,
                          gait.phi, gait.l_td, np.array(gait.p_hip), PARAMS.g)
    x0, geom = touchdown_state("slip3d", td["p_c"], td["v_c"], td["p_f"], PARAMS)
    sim = simulate_stance(stance, x0, [gait.k_s, geom["r0"]], rtol=1e-11, atol=1e-12)
    assert sim.t_liftoff is not None
    x_lo = sim.x_liftoff
    v_lo = x_lo[3:6]
    t_up = v_lo[2] / PARAMS.g
    p_lo = x_lo[0:3] + td["p_f"]
    p_next = p_lo + v_lo * t_up + np.array([0.0, 0.0, -0.5 * PARAMS.g * t_up**2])
    v_next = v_lo + np.array([0.0, 0.0, -PARAMS.g * t_up])
    return {"x_td": np.asarray(x0), "x_lo": x_lo, "p_next": p_next, "v_next": v_next,
            "t_lo": np.array(sim.t_liftoff), "fs": sim.outputs["spring_force"]}


def test_gait_exists_and_is_periodic_at_every_speed(
        gaits: dict[float, Gait], resims: dict[float, dict[str, np.ndarray]]) -> None:
    assert tuple(gaits) == SPEEDS
    for v, gait in gaits.items():
        r = resims[v]
        p0, v0 = np.array(gait.tof_position), np.array(gait.tof_velocity)
        mirrored = np.array([-p0[1], p0[2], v0[0], -v0[1], 0.0])
        nxt = np.array([r["p_next"][1], r["p_next"][2], r["v_next"][0], r["v_next"][1],
                        r["v_next"][2]])
        err = np.max(np.abs(nxt - mirrored))
        assert err < 1e-8, f"{v} m/s: periodicity error {err:.2e}"
        assert gait.periodicity_error < 1e-8
        assert abs(float(r["t_lo"]) - gait.stance_time) < 1e-8
        # one compression: the leg pushes (f_s >= 0) throughout the stance
        assert np.min(r["fs"][1:-1]) >= 0.0


def test_energy_equal_at_successive_tofs_and_vz_zero(gaits: dict[float, Gait]) -> None:
    m, g = PARAMS.m, PARAMS.g
    for gait in gaits.values():
        def energy(p: tuple[float, ...], vel: tuple[float, ...]) -> float:
            return 0.5 * m * float(np.dot(vel, vel)) + m * g * p[2]

        e0 = energy(gait.tof_position, gait.tof_velocity)
        e1 = energy(gait.next_tof_position, gait.next_tof_velocity)
        assert abs(e1 - e0) / e0 < 1e-10
        assert gait.tof_velocity[2] == 0.0 and abs(gait.next_tof_velocity[2]) < 1e-12
        # the TOF is the apex of the touchdown parabola: vz_td^2 = 2 g (z_tof - z_td)
        drop = gait.tof_position[2] - gait.touchdown_height
        assert gait.touchdown_velocity[2] == pytest.approx(-math.sqrt(2 * g * drop), rel=1e-10)
        assert gait.tof_velocity[0] == gait.speed


def test_lateral_velocity_mirrors_and_foot_on_its_track(gaits: dict[float, Gait]) -> None:
    for gait in gaits.values():
        vy = gait.tof_velocity[1]
        assert abs(vy) > 1e-3  # a real lateral sway with a 5 cm step width
        assert vy < 0.0  # before a right stance the CoM moves right, towards the foot
        assert gait.next_tof_velocity[1] == pytest.approx(-vy, abs=1e-9)
        assert gait.next_tof_position[1] == pytest.approx(-gait.tof_position[1], abs=1e-9)
        assert gait.foot_position[1] == pytest.approx(-SETTINGS.step_width / 2, abs=1e-9)
        assert gait.foot_position[2] == pytest.approx(0.0, abs=1e-12)
        assert gait.p_hip == (0.0, -SETTINGS.hip_lateral_offset, 0.0)


def test_stance_is_time_symmetric(resims: dict[float, dict[str, np.ndarray]]) -> None:
    """LO = time reversal of TD mirrored in x: (-x, y, z, vx, -vy, -vz), foot-relative."""
    flip = np.array([-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])
    for r in resims.values():
        assert np.max(np.abs(r["x_lo"] - flip * r["x_td"])) < 1e-8


def test_gait_is_plausible_for_the_humanoid(gaits: dict[float, Gait]) -> None:
    thetas = [gaits[v].theta for v in SPEEDS]
    assert all(b > a for a, b in zip(thetas, thetas[1:]))  # the leg reaches further when faster
    for gait in gaits.values():
        assert gait.l_td <= 0.97 and 0.0 < gait.theta < math.pi / 4
        assert 0.75 < gait.touchdown_height < 0.975
        assert 0.2 < gait.touchdown_span < 0.6
        assert gait.min_com_height > 0.72  # Table III's minimum CoM height holds while running
        assert gait.rest_length <= 1.0  # CoM-to-foot leg within the liftoff bound
        assert 0.08 < gait.stance_time < 0.25 and 0.1 < gait.flight_time < 0.4
        # vertical impulse per step balances gravity over stance + flight: mean GRF > m g
        assert gait.peak_vertical_grf > PARAMS.m * PARAMS.g
    g6 = gaits[6.0]
    # Table IV's landing step (theta 24.8 deg, phi -14.4 deg) is a gait-like step at 6 m/s
    assert 20.0 < math.degrees(g6.theta) < 30.0 and -20.0 < math.degrees(g6.phi) < 0.0


def test_left_leg_gait_is_the_mirror_image(gaits: dict[float, Gait]) -> None:
    right = gaits[6.0]
    left = solve_gait(6.0, replace(SETTINGS, stance_leg="left"), PARAMS)
    mirror = right.mirrored()
    assert left.leg == "left" and mirror.leg == "left"
    for name in ("tof_position", "tof_velocity", "p_hip", "foot_position", "liftoff_velocity"):
        np.testing.assert_allclose(getattr(left, name), getattr(mirror, name), atol=1e-8)
    assert left.phi == pytest.approx(-right.phi, abs=1e-8)
    assert left.theta == pytest.approx(right.theta, abs=1e-8)


def test_discretized_solution_alone_is_nearly_periodic() -> None:
    """Without the Newton polish the RK4 transcription is already periodic to ~1e-9."""
    loose = replace(SETTINGS, polish=False, periodicity_tol=1e-6)
    gait = solve_gait(6.0, loose, PARAMS)
    assert gait.polish_iterations == 0
    assert 0.0 < gait.periodicity_error < 1e-7


def test_to_dict_has_the_contract_keys_and_round_trips(gaits: dict[float, Gait]) -> None:
    gait = gaits[6.0]
    data = gait.to_dict()
    assert tuple(data)[: len(CONTRACT_KEYS)] == CONTRACT_KEYS
    for key in ("tof_position", "tof_velocity", "p_hip"):
        assert isinstance(data[key], list) and len(data[key]) == 3
    text = json.dumps({"speed": gait.speed, "gait": data})
    back = Gait.from_dict(json.loads(text)["gait"])
    assert back == gait
