"""Demonstrations as tests: MuJoCo with the controller's torques as the only input.

stand (5 s) + a 60 N, 0.2 s push on the pelvis (the only external force, via xfrc_applied);
squat (5 cm, 1 Hz CoM sinusoid); bounce (5 flights on a vertical SLIP orbit).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")
pytest.importorskip("proxsuite")

from ljump.control.controller import WholeBodyController  # noqa: E402
from ljump.control.robot import load_pinocchio  # noqa: E402
from ljump.sim import metrics  # noqa: E402
from ljump.sim.bridge import controller_robot  # noqa: E402
from ljump.sim.model import load_mujoco  # noqa: E402
from ljump.sim.mujoco_sim import Push, SimResult, simulate  # noqa: E402
from ljump.sim.scenarios import Bounce, Squat, Stand  # noqa: E402

pytestmark = pytest.mark.slow  # ~30-70 s for the file on 2 cores (three MuJoCo runs)

PUSH_START, PUSH_DURATION, PUSH_FORCE = 5.0, 0.2, 60.0


def _run(scenario, duration: float, pushes: tuple[Push, ...] = ()) -> SimResult:
    mj_model, mj_data = load_mujoco()
    pin_model, _ = load_pinocchio()
    robot = controller_robot(mj_model, pin_model, scenario.initial_qpos(mj_model))
    return simulate(mj_model, mj_data, WholeBodyController(robot), scenario, duration=duration, pushes=pushes)


@pytest.fixture(scope="module")
def stand_push() -> SimResult:
    push = Push("pelvis", (PUSH_FORCE, 0.0, 0.0), PUSH_START, PUSH_DURATION)
    return _run(Stand(), PUSH_START + 2.5, (push,))


@pytest.fixture(scope="module")
def squat() -> tuple[SimResult, Squat]:
    sc = Squat(amplitude=0.05, frequency=1.0, duration=5.0)
    return _run(sc, sc.duration), sc


@pytest.fixture(scope="module")
def bounce() -> tuple[SimResult, Bounce]:
    sc = Bounce(bounces=5)
    return _run(sc, sc.duration), sc


def test_stands_for_five_seconds(stand_push: SimResult) -> None:
    r = stand_push
    before = r.t < PUSH_START
    assert not r.fell and r.completed
    assert r.qp_failures == 0 and r.non_foot_contacts == 0
    assert np.all(r.touching["left"][before][10:]) and np.all(r.touching["right"][before][10:])
    settled = (r.t > 2.0) & before
    assert np.max(np.abs(r.com[settled] - r.com_ref[settled])) < 2e-3
    # standing support: total vertical GRF ~ m g
    fz = r.grf["left"][settled, 2] + r.grf["right"][settled, 2]
    assert np.mean(fz) == pytest.approx(72.6 * 9.81, rel=0.02)


def test_recovers_from_push(stand_push: SimResult) -> None:
    r = stand_push
    pre = r.com[np.searchsorted(r.t, PUSH_START) - 1]
    after = r.t >= PUSH_START
    dev = np.linalg.norm(r.com[after, :2] - pre[:2], axis=1)
    assert dev.max() > 2e-3  # the push did move the robot (the test can fail)
    assert np.min(r.pelvis_height) > 0.75
    assert dev[-1] < 0.02  # back within 2 cm
    assert r.touching["left"][-1] and r.touching["right"][-1]
    assert not r.fell and r.qp_failures == 0


def test_squat_tracks_vertical_sinusoid(squat) -> None:
    r, sc = squat
    assert not r.fell and r.completed
    # after the amplitude ramp (one period)
    t_from = sc.settle_time + 1.0 / sc.frequency
    assert r.com_rms_error(t_from, axis=2) <= 5e-3
    z = r.com[r.t >= t_from, 2]
    assert z.max() - z.min() > 0.09  # the full 2 x 5 cm excursion is executed


def test_bounces_with_flight_phases(bounce) -> None:
    r, sc = bounce
    assert not r.fell and r.completed and r.non_foot_contacts == 0
    airborne = ~r.touching["left"] & ~r.touching["right"]
    starts = np.flatnonzero(np.diff(airborne.astype(int)) == 1) + 1
    ends = np.flatnonzero(np.diff(airborne.astype(int)) == -1) + 1
    flights = [(s, e) for s, e in zip(starts, ends) if r.t[e] - r.t[s] > 0.05]
    assert len(flights) >= 5
    stand_z = sc.com_stand[2]
    apexes = [r.com[s:e, 2].max() - stand_z for s, e in flights]
    assert min(apexes) >= 0.05
    # ljump.sim.metrics finds the same flights and apexes (the CLI reports those)
    measured = metrics.flights(r)
    assert len(measured) == len(flights)
    np.testing.assert_allclose([f.apex - stand_z for f in measured], apexes, atol=1e-9)
    # lands and stands again at the end
    assert r.touching["left"][-1] and r.touching["right"][-1]
    assert abs(r.com[-1, 2] - stand_z) < 0.02
