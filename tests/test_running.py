"""Running state machine pieces (no MuJoCo): SLIP stance references, foot placement, swing feet,
the flight/stance state machine and the jump planner's step sequence."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from types import SimpleNamespace

import numpy as np
import pytest

from ljump.control.running import (
    FootPlacement,
    GaitSpec,
    JumpPlanner,
    PlanStep,
    RunnerSettings,
    RunningStateMachine,
    SampledStance,
    SlipRunPlanner,
    SlipStanceReference,
    StepRecord,
    SwingTrajectory,
    ballistic,
    energy_matched_stance,
    slip_stance,
    time_to_height,
)
from ljump.errors import ConfigError

G = 9.81
MASS = 72.6


def _energy(p: np.ndarray, v: np.ndarray) -> float:
    return 0.5 * float(v @ v) + G * float(p[2])


@pytest.fixture(scope="module")
def gait():
    """The 6 m/s gait of the default config and its GaitSpec (CasADi solve, ~2 s)."""
    from ljump.config import load_config
    from ljump.gait.feedback import foot_placement_gain
    from ljump.gait.running import solve_gait

    cfg = load_config()
    g = solve_gait(6.0, cfg.gait, cfg.model)
    return g, GaitSpec.from_gait(g, foot_placement_gain(g, cfg.gait, cfg.model), cfg.model.m, cfg.model.g)


def _touchdown(theta: float = 0.45) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    foot = np.array([0.4, -0.02, 0.0])
    com = foot + 0.97 * np.array([-math.sin(theta), 0.0, math.cos(theta)])
    return com, np.array([6.0, 0.05, -1.4]), foot


def test_plain_slip_stance_conserves_energy_and_lifts_off_at_rest_length() -> None:
    com, vel, foot = _touchdown()
    st = slip_stance(com, vel, foot, 20e3, MASS)
    assert 0.08 < st.duration < 0.3
    assert abs(_energy(st.liftoff_position, st.liftoff_velocity) - _energy(com, vel)) < 2e-3
    assert abs(np.linalg.norm(st.liftoff_position - foot) - np.linalg.norm(com - foot)) < 2e-3
    assert st.liftoff_velocity[2] > 0.0 and np.min(st.position[:, 2]) < com[2] - 0.05


def _vector_slip_reference(com, vel, foot, k_s, mass, extension, extension_time, t0, dt=5e-4):
    """The SLIP stance as 3-vector numpy RK4 (the form slip_stance had until the nineteenth
    session), liftoff interpolated to r = rest: (t, p - foot, v) samples."""
    grav = np.array([0.0, 0.0, -9.81])
    p, v, t = com - foot, vel.copy(), t0
    r0 = float(np.linalg.norm(p))

    def rest(t: float) -> float:
        s = min(max(t / extension_time, 0.0), 1.0)
        return r0 + extension * (3 * s * s - 2 * s**3)

    def acc(t: float, x: np.ndarray) -> np.ndarray:
        r = float(np.linalg.norm(x))
        return max(k_s * (rest(t) - r), 0.0) / mass * x / r + grav

    ts, ps, vs = [t], [p], [v]
    while True:
        k1v, k1a = v, acc(t, p)
        k2v, k2a = v + 0.5 * dt * k1a, acc(t + 0.5 * dt, p + 0.5 * dt * k1v)
        k3v, k3a = v + 0.5 * dt * k2a, acc(t + 0.5 * dt, p + 0.5 * dt * k2v)
        k4v, k4a = v + dt * k3a, acc(t + dt, p + dt * k3v)
        p_new = p + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        v_new = v + dt / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a)
        r_new = float(np.linalg.norm(p_new))
        if t + dt > 0.02 and r_new >= rest(t + dt) and float(p_new @ v_new) > 0.0:
            d_old, d_new = float(np.linalg.norm(p)) - rest(t), r_new - rest(t + dt)
            w = min(max(-d_old / (d_new - d_old), 0.0), 1.0)
            return np.array(ts + [t + w * dt]), np.array(ps + [(1 - w) * p + w * p_new]), np.array(vs + [(1 - w) * v + w * v_new])
        p, v, t = p_new, v_new, t + dt
        ts.append(t)
        ps.append(p)
        vs.append(v)


def test_slip_stance_equals_the_vector_rk4_to_the_bit() -> None:
    # slip_stance integrates in scalar floats for speed (6.7x: 1.5 against 10 ms per stance);
    # its samples must stay the vector form's bits, since every simulation re-plans with it.
    rng = np.random.default_rng(3)
    for _ in range(20):
        com, vel, foot = _touchdown(float(rng.uniform(0.3, 0.5)))
        vel = vel + rng.normal(0.0, 0.3, 3)
        extension, t0 = float(rng.uniform(-0.06, 0.06)), float(rng.choice([0.0, 0.03]))
        st = slip_stance(com, vel, foot, 40e3, MASS, extension=extension, extension_time=0.12, t0=t0, g=9.81)
        t, p, v = _vector_slip_reference(com, vel, foot, 40e3, MASS, extension, 0.12, t0)
        assert st.t.tobytes() == t.tobytes()
        assert st.position.tobytes() == (p + foot).tobytes()
        assert st.velocity.tobytes() == v.tobytes()


def test_vertical_slip_bounce_is_symmetric() -> None:
    foot = np.zeros(3)
    st = slip_stance(np.array([0.0, 0.0, 0.97]), np.array([0.0, 0.0, -1.5]), foot, 20e3, MASS)
    np.testing.assert_allclose(st.liftoff_velocity, [0.0, 0.0, 1.5], atol=5e-3)
    np.testing.assert_allclose(st.position[:, :2], 0.0, atol=1e-12)


def test_energy_matching_reaches_the_target_with_a_push() -> None:
    com, vel, foot = _touchdown()
    target = _energy(com, vel) + 1.0  # 1 J/kg more than the touchdown state has
    st, ext = energy_matched_stance(com, vel, foot, 20e3, MASS, target)
    assert ext > 0.0
    assert abs(_energy(st.liftoff_position, st.liftoff_velocity) - target) < 1e-2
    st_low, ext_low = energy_matched_stance(com, vel, foot, 20e3, MASS, target - 2.0)
    assert ext_low < 0.0


def test_replanned_reference_follows_the_measured_state() -> None:
    com, vel, foot = _touchdown()
    ref = SlipStanceReference.at_touchdown(com, vel, foot, 20e3, MASS, _energy(com, vel), offset=np.array([0, 0, 0.06]))
    p0, _, _ = ref.at(0.0)
    np.testing.assert_allclose(p0, com, atol=1e-12)  # the offset is removed and put back
    p, v, _ = ref.at(0.03)
    measured = p + np.array([0.01, 0.0, -0.01])
    ref.update(0.03, measured, v)
    np.testing.assert_allclose(ref.at(0.03)[0], measured, atol=1e-9)


def test_sampled_stance_continues_ballistically_after_liftoff() -> None:
    t = np.array([0.0, 0.1])
    pos = np.array([[0.0, 0.0, 0.9], [0.5, 0.0, 0.95]])
    vel = np.array([[5.0, 0.0, 0.0], [5.0, 0.0, 1.0]])
    st = SampledStance(t, pos, vel, np.zeros((2, 3)), np.zeros(3))
    p, v, a = st.at(0.2)
    np.testing.assert_allclose(p, [1.0, 0.0, 0.95 + 0.1 - 0.5 * G * 0.01])
    np.testing.assert_allclose(v, [5.0, 0.0, 1.0 - G * 0.1])
    np.testing.assert_allclose(st.at(0.05)[0], [0.25, 0.0, 0.925])


def test_placement_at_the_gait_tof_reproduces_the_gait_touchdown(gait) -> None:
    g, spec = gait
    fp = FootPlacement(spec, lane_gain=0.0)
    pl = fp.plan("right", 0.0, np.array(g.tof_position), np.array(g.tof_velocity))
    np.testing.assert_allclose(pl.tof_error, 0.0, atol=1e-9)
    np.testing.assert_allclose(pl.foot, g.foot_position, atol=1e-6)
    assert abs(pl.touchdown_time - time_to_height(np.array(g.tof_position), np.array(g.tof_velocity), g.touchdown_height)) < 1e-9
    assert abs(pl.com[2] - g.touchdown_height) < 1e-6


def test_placement_corrects_with_the_dead_beat_gain_and_mirrors_it(gait) -> None:
    _, spec = gait
    fp = FootPlacement(spec, lane_gain=0.0)
    err = np.array([0.02, 0.1, 0.03])
    th, ph = fp.angles("right", err)
    d = spec.gain @ err
    assert th == pytest.approx(spec.theta + d[0]) and ph == pytest.approx(spec.phi + d[1])
    th_l, ph_l = fp.angles("left", err * np.array([1, 1, -1]))
    assert th_l == pytest.approx(th) and ph_l == pytest.approx(-ph)
    # corrections are bounded
    th_big, _ = fp.angles("right", np.array([5.0, 0.0, 0.0]))
    assert abs(th_big - spec.theta) == pytest.approx(fp.max_correction)


def test_speed_term_places_the_foot_closer_when_slow(gait) -> None:
    _, spec = gait
    fp = FootPlacement(spec, lane_gain=0.0, speed_gain=0.2)
    th_slow, _ = fp.angles("right", np.array([0.0, -0.5, 0.0]))
    th_nom, _ = fp.angles("right", np.zeros(3))
    assert th_slow < th_nom


def test_pitch_momentum_above_the_deadband_places_the_foot_closer(gait) -> None:
    g, spec = gait
    fp = FootPlacement(spec, lane_gain=0.0, pitch_momentum_gain=-0.005, pitch_momentum_deadband=8.0)
    th_nom, ph_nom = fp.angles("right", np.zeros(3))
    assert fp.angles("right", np.zeros(3), 5.0) == (th_nom, ph_nom)  # inside the deadband
    assert fp.angles("right", np.zeros(3), -30.0) == (th_nom, ph_nom)  # pitching backward: off
    th, ph = fp.angles("right", np.zeros(3), 20.0)
    assert th == pytest.approx(th_nom - 0.005 * 12.0) and ph == ph_nom
    # outside the dead-beat correction's bound: it still acts on a saturated correction
    th_big, _ = fp.angles("right", np.array([5.0, 0.0, 0.0]), 20.0)
    th_big0, _ = fp.angles("right", np.array([5.0, 0.0, 0.0]))
    assert th_big == pytest.approx(th_big0 - 0.06)
    tof, v = np.array(g.tof_position), np.array(g.tof_velocity)
    near, far = fp.plan("right", 0.0, tof, v, 20.0), fp.plan("right", 0.0, tof, v)
    assert near.foot[0] < far.foot[0] - 0.02  # the foot ~5 cm closer under the body


def test_the_state_machine_places_feet_with_the_measured_pitch_momentum(gait) -> None:
    g, spec = gait
    fp = FootPlacement(spec, lane_gain=0.0, pitch_momentum_gain=-0.005, pitch_momentum_deadband=8.0)
    sm = RunningStateMachine(spec, SlipRunPlanner(spec, energy_matching=False), placement=fp)
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity)
    feet = {"right": com + np.array([0.3, -0.09, -0.85]), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    air = {"right": False, "left": False}
    sm.reference(0.001, com, vel, feet, air)
    theta0 = sm.current_placement.theta
    sm.reference(0.002, com, vel, feet, air, np.array([0.0, 20.0, 0.0]))
    assert sm.current_placement.theta == pytest.approx(theta0 - 0.06, abs=1e-3)


def test_com_offset_shifts_the_template_not_the_foot(gait) -> None:
    g, spec = gait
    from dataclasses import replace

    off = replace(spec, com_offset=0.06)
    tof = np.array(g.tof_position) + np.array([0, 0, 0.06])
    pl = FootPlacement(off, lane_gain=0.0).plan("right", 0.0, tof, np.array(g.tof_velocity))
    np.testing.assert_allclose(pl.foot, g.foot_position, atol=1e-6)
    assert pl.com[2] == pytest.approx(g.touchdown_height + 0.06, abs=1e-6)


def test_swing_trajectory_ends_and_retargets_continuously() -> None:
    sw = SwingTrajectory(
        np.array([-0.4, -0.1]), np.array([-6.0, 0.0]), 0.0, 0.0, np.array([0.4, -0.1]), np.array([-3.0, 0.0]),
        0.7, 0.0, apex_z=0.35, descent_speed=0.6,
    )
    com, vcom = np.array([0.0, 0.0, 1.0]), np.array([6.0, 0.0, 0.0])
    start = sw.at(0.0, com, vcom)
    np.testing.assert_allclose(start.position, [-0.4, -0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(start.velocity[:2], [0.0, 0.0], atol=1e-12)  # foot at rest on the ground
    end = sw.at(0.7, com, vcom)
    np.testing.assert_allclose(end.position, [0.4, -0.1, 0.0], atol=1e-9)
    assert end.velocity[2] == pytest.approx(-0.6)
    mid = sw.at(0.35, com, vcom)
    assert mid.position[2] > 0.2  # lifted
    late = sw.at(1.0, com, vcom)
    assert late.position[2] == pytest.approx(-sw.end_depth)  # keeps pressing down when late
    before = sw.at(0.3, com, vcom)
    sw.retarget(0.3, np.array([0.5, -0.05]), 0.75)
    after = sw.at(0.3, com, vcom)
    np.testing.assert_allclose(after.position, before.position, atol=1e-9)
    np.testing.assert_allclose(after.velocity, before.velocity, atol=1e-9)
    np.testing.assert_allclose(sw.at(0.75, com, vcom).position[:2], [0.5, -0.05], atol=1e-9)


@pytest.mark.parametrize(("stances", "rolls"), [(("run", "thrust", "landing"), True), (("thrust", "landing"), False)])
def test_a_stance_allows_toe_off_by_its_label(gait, stances, rolls) -> None:
    g, spec = gait
    settings = RunnerSettings(toe_off_stances=stances)
    sm = RunningStateMachine(spec, SlipRunPlanner(spec, energy_matching=False), settings=settings)
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity)
    feet = {"right": np.array(g.foot_position), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    flight = sm.reference(0.0, com, vel, feet, {"right": False, "left": False})
    t = sm.current_placement.touchdown_time
    stance = sm.reference(t, np.array(g.touchdown_position), np.array(g.touchdown_velocity), feet, {"right": True, "left": False})
    assert flight.stance == frozenset() and stance.stance == frozenset({"right"}) and sm.label == "run"
    assert stance.toe_off is rolls


def test_unknown_toe_off_stances_are_refused() -> None:
    with pytest.raises(ConfigError, match="toe_off_stances='run,jump'.*run,thrust,landing"):
        RunnerSettings(toe_off_stances=("run", "jump"))


def _steps(*labels: str) -> list[StepRecord]:
    nan3 = (np.nan, np.nan, np.nan)
    return [StepRecord("right", label, 0.0, 0.1, nan3, nan3, nan3, nan3, nan3) for label in labels]


def test_run_on_toe_off_rolls_after_the_landing_only_and_later_in_its_first_stances() -> None:
    """``run-on``: the running stances after a jump's landing; the ramp shifts their toe-off
    margin by -0.2 rad in the first, linearly to 0 at the n-th (docs/humanoid-jump.md,
    sixteenth session)."""
    run_on = RunnerSettings(toe_off_stances=("run-on",), toe_off_ramp_stances=4)
    approach = _steps("run", "run", "run")
    assert run_on.toe_off("run", approach) == (False, 0.0)
    assert run_on.toe_off("thrust", approach)[0] is False
    assert run_on.toe_off("landing", _steps("run", "thrust"))[0] is False
    jump = _steps("run", "thrust", "landing")
    shifts = [run_on.toe_off("run", jump + _steps(*["run"] * k)) for k in range(7)]
    assert all(allowed for allowed, _ in shifts)
    np.testing.assert_allclose([shift for _, shift in shifts], [-0.2, -0.15, -0.1, -0.05, 0.0, 0.0, 0.0], atol=1e-12)
    # every running stance rolls with "run"; the ramp still shifts the run-on's only
    everywhere = RunnerSettings(toe_off_stances=("run",), toe_off_ramp_stances=4)
    assert everywhere.toe_off("run", approach) == (True, 0.0)
    assert everywhere.toe_off("run", jump) == (True, pytest.approx(-0.2))
    # without a ramp the run-on rolls at the stop at once, as the other stances do
    assert RunnerSettings(toe_off_stances=("run-on",)).toe_off("run", jump) == (True, 0.0)
    with pytest.raises(ConfigError, match="toe_off_ramp_stances=-1 is not allowed"):
        RunnerSettings(toe_off_ramp_stances=-1)


def test_approach_lean_acts_from_its_stance_through_the_flight_into_the_thrust_only() -> None:
    """The torso target's extra pitch before a thrust (docs/humanoid-jump.md, seventeenth
    session): off before the stance with index ``approach_lean_from``, on from it through the
    flight into the thrust, off from the thrust's touchdown on; validated."""
    lean = RunnerSettings(approach_lean=0.4, approach_lean_from=5)
    assert lean.torso_lean("run", "stance", _steps(*["run"] * 4)) == 0.0  # the fifth stance
    assert lean.torso_lean("run", "flight", _steps(*["run"] * 4)) == 0.0
    assert lean.torso_lean("run", "stance", _steps(*["run"] * 5)) == 0.4  # the sixth
    assert lean.torso_lean("thrust", "flight", _steps(*["run"] * 6)) == 0.4  # into the thrust
    assert lean.torso_lean("thrust", "stance", _steps(*["run"] * 6)) == 0.0
    assert lean.torso_lean("landing", "flight", _steps(*["run"] * 6, "thrust")) == 0.0
    assert lean.torso_lean("run", "stance", _steps(*["run"] * 6, "thrust", "landing")) == 0.0
    assert RunnerSettings().torso_lean("run", "stance", _steps(*["run"] * 9)) == 0.0  # off by default
    with pytest.raises(ConfigError, match="approach_lean_from=-1 is not allowed"):
        RunnerSettings(approach_lean_from=-1)
    with pytest.raises(ConfigError, match="approach_lean=2.0 is not allowed"):
        RunnerSettings(approach_lean=2.0)


def test_approach_lean_until_ends_the_leaning_running_stances_and_keeps_the_flight_into_the_thrust() -> None:
    """With ``approach_lean_until`` a postponed thrust's extra running stances run upright
    (docs/humanoid-jump.md, thirty-fourth session); validated against ``approach_lean_from``."""
    lean = RunnerSettings(approach_lean=0.3, approach_lean_from=5, approach_lean_until=6)
    assert lean.torso_lean("run", "stance", _steps(*["run"] * 5)) == 0.3  # the sixth stance leans
    assert lean.torso_lean("thrust", "flight", _steps(*["run"] * 6)) == 0.3  # a thrust after six
    assert lean.torso_lean("run", "flight", _steps(*["run"] * 6)) == 0.0  # the thrust postponed
    assert lean.torso_lean("run", "stance", _steps(*["run"] * 6)) == 0.0
    assert lean.torso_lean("thrust", "flight", _steps(*["run"] * 8)) == 0.3  # into a thrust after eight
    assert lean.torso_lean("thrust", "stance", _steps(*["run"] * 8)) == 0.0
    unbounded = RunnerSettings(approach_lean=0.3, approach_lean_from=5)
    assert unbounded.torso_lean("run", "stance", _steps(*["run"] * 7)) == 0.3  # the default: every one
    for bad in (5, 3, 6.0, True):
        with pytest.raises(ConfigError, match=f"approach_lean_until={bad!r} is not allowed"):
            RunnerSettings(approach_lean=0.3, approach_lean_from=5, approach_lean_until=bad)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("shared_fields", "landing_field", "landing_value", "per_label", "expected_shared", "expected_own", "bads"),
    [
        # running touchdowns aim at touchdown_clearance, the thrust's at jump_touchdown_clearance,
        # the landing's at landing_touchdown_clearance when set (else the thrust's); [0, 0.2] m
        ({"touchdown_clearance": 0.0, "jump_touchdown_clearance": 0.03}, "landing_touchdown_clearance", 0.01,
         RunnerSettings.clearance, [0.0, 0.03, 0.03], [0.0, 0.03, 0.01], (-0.01, 0.5, float("nan"))),
        # every swing retracts by retraction unless it swings into the landing and
        # landing_retraction is set; a fraction in [0, 1]
        ({"retraction": 0.5}, "landing_retraction", 0.25,
         RunnerSettings.retraction_for, [0.5, 0.5, 0.5], [0.5, 0.5, 0.25], (-0.1, 1.5, float("nan"))),
    ],
    ids=["touchdown_clearance", "retraction"],
)
def test_the_landing_has_its_own_value_when_set_and_shares_the_others_otherwise(
    shared_fields, landing_field, landing_value, per_label, expected_shared, expected_own, bads
) -> None:
    """A per-label setting: the landing's own field, ``None`` by default, falls back to the
    shared value; set, it changes the landing only; out of range, it is refused by name."""
    labels = ("run", "thrust", "landing")
    shared = RunnerSettings(**shared_fields, **{landing_field: None})
    assert [per_label(shared, label) for label in labels] == expected_shared
    own = RunnerSettings(**shared_fields, **{landing_field: landing_value})
    assert [per_label(own, label) for label in labels] == expected_own
    for bad in bads:
        with pytest.raises(ConfigError, match=f"{landing_field}="):
            RunnerSettings(**{landing_field: bad})


def test_state_machine_switches_on_contact_and_reference_end(gait) -> None:
    g, spec = gait
    sm = RunningStateMachine(spec, SlipRunPlanner(spec, energy_matching=False))
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity)
    feet = {"right": com + np.array([0.3, -0.09, -0.85]), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    ref = sm.reference(0.0, com, vel, feet, {"right": False, "left": False})
    assert sm.phase == "flight" and ref.stance == frozenset() and set(ref.foot_targets) == {"right", "left"}
    # a contact of the wrong foot, before min_flight, or long before the planned touchdown
    # (toe drag) is not a touchdown
    def flight(t: float):
        return ballistic(com, vel, t)

    sm.reference(0.01, *flight(0.01), feet, {"right": True, "left": False})
    assert sm.phase == "flight"
    sm.reference(0.06, *flight(0.06), feet, {"right": True, "left": False})
    assert sm.phase == "flight"
    sm.reference(0.1, *flight(0.1), feet, {"right": False, "left": True})
    assert sm.phase == "flight"
    t_td = sm.current_placement.touchdown_time
    assert t_td == pytest.approx(time_to_height(com, vel, g.touchdown_height), abs=1e-9)
    td_com = np.array(g.touchdown_position)
    td_vel = np.array(g.touchdown_velocity)
    feet["right"] = np.array(g.foot_position)
    ref = sm.reference(0.15, td_com, td_vel, feet, {"right": True, "left": False})
    assert sm.phase == "stance" and ref.stance == frozenset({"right"}) and set(ref.foot_targets) == {"left"}
    np.testing.assert_allclose(ref.com, td_com, atol=1e-9)
    duration = sm.stance_ref.duration
    assert duration == pytest.approx(g.stance_time, abs=2e-3)  # plain SLIP from the gait touchdown
    sm.reference(0.15 + duration + 1e-3, td_com, td_vel, feet, {"right": True, "left": False})
    assert sm.phase == "flight" and sm.next_leg == "left"
    assert len(sm.steps) == 1 and sm.steps[0].leg == "right" and sm.steps[0].label == "run"
    assert sm.steps[0].touchdown_time == pytest.approx(0.15)
    # the touchdown came this long after the placement's prediction, as recorded
    assert sm.steps[0].planned_touchdown_time == pytest.approx(t_td, abs=1e-9) and t_td < 0.15


@pytest.mark.parametrize(("error", "after_start", "after_one_step"), [(-0.3, 5.7, 5.85), (0.3, 6.3, 6.15), (-0.1, None, None)])
def test_a_release_off_the_gait_speed_is_ramped_back(gait, error, after_start, after_one_step) -> None:
    # aiming at 6 m/s from the first step after a 5.7 m/s release, 15 of 32 six-second runs
    # completed; with the aim ramped at recovery_rate per step, 25 of 32 (RunningStateMachine.start)
    g, spec = gait
    sm = RunningStateMachine(spec, SlipRunPlanner(spec, energy_matching=False), placement=FootPlacement(spec))
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity) + np.array([error, 0.0, 0.0])
    feet = {"right": com + np.array([0.3, -0.09, -0.85]), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    target = sm.placement.speed_target
    assert (target is None) if after_start is None else target == pytest.approx(after_start)
    t_td = sm.current_placement.touchdown_time
    td_com, td_vel = ballistic(com, vel, t_td)
    feet["right"] = np.array([td_com[0] + 0.3, -0.09, 0.0])
    sm.reference(t_td, td_com, td_vel, feet, {"right": True, "left": False})
    assert sm.phase == "stance"
    sm.reference(t_td + sm.stance_ref.duration + 1e-3, td_com, td_vel, feet, {"right": True, "left": False})
    assert sm.phase == "flight" and sm.steps[-1].label == "run"
    target = sm.placement.speed_target
    assert (target is None) if after_one_step is None else target == pytest.approx(after_one_step)


def _one_stance(sm: RunningStateMachine, t: float, com: np.ndarray, vel: np.ndarray, feet: dict[str, np.ndarray],
                label: str, liftoff_speed: float) -> float:
    """Drive ``sm`` through its next stance, expected to be ``label``: touchdown at the
    placement's time (at least 60 ms after ``t`` [s]) with the foot 0.3 m ahead of the CoM,
    liftoff after the reference's duration at ``liftoff_speed`` forward and 1 m/s up [m/s].
    Returns the liftoff time [s]."""
    leg = sm.next_leg
    t = max(sm.current_placement.touchdown_time, t + 0.06)
    td_com, td_vel = ballistic(com, vel, 0.1)
    feet[leg] = np.array([td_com[0] + 0.3, feet[leg][1], 0.0])
    touching = {"right": leg == "right", "left": leg == "left"}
    sm.reference(t, td_com, td_vel, feet, touching)
    assert sm.phase == "stance" and sm.label == label
    t += sm.stance_ref.duration + 1e-3
    sm.reference(t, td_com, np.array([liftoff_speed, 0.0, 1.0]), feet, touching)
    assert sm.phase == "flight" and sm.steps[-1].label == label
    return t


@pytest.mark.parametrize("error", [0.3, -0.3])
def test_an_approach_speed_error_is_held_until_the_landing(gait, error) -> None:
    """RunnerSettings.approach_speed_error: the aim stays at the gait's speed plus the error
    through the approach's running stances (no ramp back, unlike a release off the speed),
    and after the landing the run aims at the speed it has, as after any landing."""
    g, spec = gait

    class RunRunLanding(SlipRunPlanner):
        def next_label(self, index: int) -> str:
            return ("run", "run", "landing")[index] if index < 3 else "run"

    settings = RunnerSettings(approach_speed_error=error)
    sm = RunningStateMachine(spec, RunRunLanding(spec, energy_matching=False), placement=FootPlacement(spec),
                             settings=settings)
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity) + np.array([error, 0.0, 0.0])
    feet = {"right": com + np.array([0.3, -0.09, -0.85]), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    held = spec.speed + error
    assert sm.placement.speed_target == pytest.approx(held) and sm.planner.speed_target == pytest.approx(held)
    t = 0.0
    landing_speed = 6.45
    for k, label in enumerate(("run", "run", "landing")):
        t = _one_stance(sm, t, com, vel, feet, label, landing_speed if label == "landing" else held)
        if label == "run":
            assert sm.placement.speed_target == pytest.approx(held), f"stance {k}: the aim moved"
    assert sm.placement.speed_target == pytest.approx(landing_speed)  # the landing's rule takes over


def test_an_approach_speed_error_beyond_a_metre_per_second_is_a_config_error() -> None:
    for bad in (1.5, -2.0, float("nan")):
        with pytest.raises(ConfigError, match="approach_speed_error"):
            RunnerSettings(approach_speed_error=bad)


@pytest.mark.parametrize(("liftoff_speed", "aim"), [(6.45, 6.45), (5.6, 5.6), (6.1, None)])
def test_the_run_after_a_landing_aims_at_the_landing_speed_either_way(gait, liftoff_speed, aim) -> None:
    # braking from a 6.3-6.6 m/s landing to 6 m/s in one step: 8 and 8 of 32 jittered
    # run-jump-runs completed; with the aim ramped down from the landing speed, 11 and 12 of 32
    g, spec = gait

    class LandingFirst(SlipRunPlanner):
        def next_label(self, index: int) -> str:
            return "landing" if index == 0 else "run"

    sm = RunningStateMachine(spec, LandingFirst(spec, energy_matching=False), placement=FootPlacement(spec))
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity)
    feet = {"right": com + np.array([0.3, -0.09, -0.85]), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    assert sm.placement.speed_target is None  # released at the gait's speed
    t_td = sm.current_placement.touchdown_time
    td_com, td_vel = ballistic(com, vel, t_td)
    feet["right"] = np.array([td_com[0] + 0.3, -0.09, 0.0])
    sm.reference(t_td, td_com, td_vel, feet, {"right": True, "left": False})
    lo_vel = np.array([liftoff_speed, 0.0, 1.0])
    sm.reference(t_td + sm.stance_ref.duration + 1e-3, td_com, lo_vel, feet, {"right": True, "left": False})
    assert sm.steps[-1].label == "landing" and sm.phase == "flight"
    target = sm.placement.speed_target
    assert (target is None) if aim is None else target == pytest.approx(aim)


def test_the_thrust_leg_comes_down_like_a_running_foot_after_the_landing(gait) -> None:
    """The thrust leg's swing through the jump's flight hovers at its tuck height (descent
    speed 0). Retargeted at the landing's liftoff for its running touchdown, it must descend at
    the running speed and go on below the ground if late. With the tuck's 0, the first running
    touchdown after the landing came 76-87 ms late in the jumps that fell two steps after the
    landing, and 15-31 ms late in jumps that completed. A tuck outside [0, swing_height] is
    refused."""
    g, spec = gait

    class ThrustThenLanding(SlipRunPlanner):
        def next_label(self, index: int) -> str:
            return ("thrust", "landing")[index] if index < 2 else "run"

    for bad in (-0.01, 0.4, float("nan")):
        with pytest.raises(ConfigError, match="jump_tuck_height="):
            RunnerSettings(jump_tuck_height=bad)
    settings = RunnerSettings(jump_tuck_height=0.17)
    sm = RunningStateMachine(spec, ThrustThenLanding(spec, energy_matching=False), placement=FootPlacement(spec),
                             settings=settings)
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity)
    feet = {"right": com + np.array([0.3, -0.09, -0.85]), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    t = 0.0
    for label in ("thrust", "landing"):
        t = _one_stance(sm, t, com, vel, feet, label, 6.0)
        if label == "thrust":
            tuck = sm.swing["right"]
            assert tuck.descent_speed == 0.0  # the tuck through the jump's flight, hovering at its height
            assert tuck._vertical(tuck.t_end)[0] == pytest.approx(sm.placement.ground_height + 0.17)
    swing = sm.swing["right"]
    assert sm.next_leg == "right" and swing.descent_speed == sm.settings.descent_speed > 0.0
    z_late, _, _ = swing._vertical(swing.t_end + 0.05)
    assert z_late < swing.ground  # a late foot is still sent down


def _fake_plan() -> SimpleNamespace:
    """A two-stance plan: thrust (right) on [0.2, 0.35], landing (left) on [0.8, 0.95]."""
    t = np.linspace(0.0, 1.0, 1001)
    pos = np.c_[6.0 * t, np.zeros_like(t), 0.9 + 0.05 * np.sin(6 * t)]
    vel = np.gradient(pos, t, axis=0)
    seg = SimpleNamespace
    segments = (
        seg(kind="flight", step="thrust", t_start=0.0, t_end=0.2, contact=-1),
        seg(kind="stance", step="thrust", t_start=0.2, t_end=0.35, contact=0),
        seg(kind="flight", step="landing", t_start=0.35, t_end=0.8, contact=-1),
        seg(kind="stance", step="landing", t_start=0.8, t_end=0.95, contact=1),
    )
    contacts = (
        SimpleNamespace(foot="right", position=(1.5, -0.02, 0.0)),
        SimpleNamespace(foot="left", position=(5.1, 0.01, 0.0)),
    )
    return SimpleNamespace(t=t, com_position=pos, com_velocity=vel, com_acceleration=np.zeros_like(pos),
                           segments=segments, contacts=contacts)


def test_jump_planner_sequence_and_plan_steps(gait) -> None:
    _, spec = gait
    plan = _fake_plan()
    jp = JumpPlanner.from_plan(plan, SlipRunPlanner(spec), steps_before=4)
    assert [jp.next_label(i) for i in range(8)] == ["run"] * 4 + ["thrust", "landing", "run", "run"]
    assert jp.thrust.leg == "right" and jp.landing.leg == "left"
    assert jp.thrust.t[0] == 0.0 and jp.thrust.t[-1] == pytest.approx(0.15)
    with pytest.raises(ConfigError):
        JumpPlanner.from_plan(plan, SlipRunPlanner(spec), steps_before=-1)
    with pytest.raises(ConfigError):
        PlanStep.from_plan(plan, "somersault")


def test_a_mirrored_plan_step_is_the_same_stance_on_the_other_leg() -> None:
    step = PlanStep.from_plan(_fake_plan(), "thrust")
    step.velocity[:, 1] = 0.3  # give the lateral components something to flip
    m = step.mirrored()
    assert (step.leg, m.leg) == ("right", "left")
    for name in ("com_rel", "velocity", "acceleration"):
        a, b = getattr(step, name), getattr(m, name)
        np.testing.assert_array_equal(b[:, [0, 2]], a[:, [0, 2]])
        np.testing.assert_array_equal(b[:, 1], -a[:, 1])
    np.testing.assert_array_equal(m.foot_rel, step.foot_rel * [1, -1, 1])
    np.testing.assert_array_equal(m.plan_foot, step.plan_foot * [1, -1, 1])
    back = m.mirrored()
    assert back.leg == "right"
    np.testing.assert_array_equal(back.velocity, step.velocity)


def test_an_odd_step_count_puts_the_thrust_on_the_other_leg_with_the_mirrored_plan(gait) -> None:
    _, spec = gait
    plan = _fake_plan()
    jp = JumpPlanner.from_plan(plan, SlipRunPlanner(spec), steps_before=3)
    nominal = PlanStep.from_plan(plan, "thrust")
    com, vel = np.array([3.0, 0.0, 1.0]), np.array([6.0, 0.0, 0.5])
    for index, leg in enumerate(["left", "right", "left", "right"], start=1):  # liftoffs before stances 1-4
        jp.steer(index, leg, com, vel)
        if index < 3:
            assert jp.thrust.leg == "right" and not jp.mirrored
    assert [jp.next_label(i) for i in range(6)] == ["run"] * 3 + ["thrust", "landing", "run"]
    assert jp.mirrored and jp.thrust.leg == "left" and jp.landing.leg == "right"
    np.testing.assert_allclose(jp.thrust.foot_rel, nominal.foot_rel * [1, -1, 1])


def _runup_planner(spec: GaitSpec) -> JumpPlanner:
    """A planner over a board at x = 9 m reached 1.3 m after the calibration's last apex,
    the thrust allowed at stances 6-8; the plan's thrust is on the right leg."""
    from ljump.control.runup import RunUp

    return JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=6, runup=RunUp(9.0, 1.3, 6, 8))


def _flight_to_apex(apex_x: float) -> tuple[np.ndarray, np.ndarray]:
    """A liftoff state (CoM, velocity) whose ballistic flight peaks at x = ``apex_x``."""
    vel = np.array([6.0, 0.0, 0.49])
    return np.array([apex_x - 6.0 * 0.49 / G, 0.0, 1.0]), vel


def test_a_late_runup_takes_one_more_step_and_thrusts_off_the_other_leg(gait) -> None:
    _, spec = gait
    jp = _runup_planner(spec)
    # liftoffs before stances 5, 6, 7: apexes 1.2 m apart; at stance 6 the board is 0.8 m
    # beyond the calibrated lead (more than half a stride), at stance 7 0.4 m short of it
    for index, leg, apex_x in ((5, "left", 5.7), (6, "right", 6.9), (7, "left", 8.1)):
        jp.steer(index, leg, *_flight_to_apex(apex_x))
        assert jp.next_label(index) == ("thrust" if index == 7 else "run")
    assert jp.next_label(8) == "landing"
    assert jp.mirrored and jp.thrust.leg == "left"
    assert jp.steering["thrust_index"] == 7 and jp.steering["lead_error"] == pytest.approx(-0.4, abs=1e-9)
    assert jp.steering["stride"] == pytest.approx(1.2, abs=1e-9)


def test_the_runup_judges_the_next_apex_by_the_mean_stride_not_the_last(gait) -> None:
    """Apexes 1.2, 1.2, 1.0 then 0.8 m apart: at stance 6 the board is 0.45 m beyond the
    calibrated lead. Half the last stride (0.4 m) would wait for stance 7, 0.35 m past the
    lead; half the mean stride (1.05 m) takes stance 6, the nearer one. The twentieth
    session's 0.3 m/s slow approach met this case (0.415 m against half of 0.822 m), and its
    stance 7 lay 0.92 m past the lead, where no thrust plan reached the board."""
    _, spec = gait
    jp = _runup_planner(spec)
    for index, leg, apex_x in ((2, "right", 3.05), (3, "left", 4.25), (4, "right", 5.45), (5, "left", 6.45),
                               (6, "right", 7.25)):
        jp.steer(index, leg, *_flight_to_apex(apex_x))
    assert jp.steering is not None and jp.steering["thrust_index"] == 6
    assert jp.steering["stride"] == pytest.approx(1.05, abs=1e-9)
    assert jp.steering["lead_error"] == pytest.approx(0.45, abs=1e-9)
    assert jp.next_label(6) == "thrust" and not jp.mirrored


def test_a_runup_on_its_lead_thrusts_at_the_planned_stance_on_the_plan_leg(gait) -> None:
    _, spec = gait
    jp = _runup_planner(spec)
    jp.steer(6, "right", *_flight_to_apex(7.7))
    assert [jp.next_label(i) for i in range(5, 9)] == ["run", "thrust", "landing", "run"]
    assert not jp.mirrored and jp.thrust.leg == "right"


def test_the_re_solves_of_a_mirrored_thrust_see_the_mirrored_state_and_come_back_mirrored(gait) -> None:
    _, spec = gait
    jp = _runup_planner(spec)
    plan = _fake_plan()
    seen = []

    def replan(apex: np.ndarray, velocity: np.ndarray) -> tuple[PlanStep, PlanStep]:
        seen.append((apex.copy(), velocity.copy()))
        return PlanStep.from_plan(plan, "thrust"), PlanStep.from_plan(plan, "landing")  # right, left

    jp.replan = replan
    jp.steer(7, "left", *_flight_to_apex(7.7))  # stance 7 (left) on the lead: mirrored
    com, vel = np.array([7.7, 0.04, 1.0]), np.array([6.0, 0.2, -0.1])  # descending: re-solve now
    jp.placement("thrust", "left", 1.0, com, vel)
    np.testing.assert_allclose(seen[0][0], (com - jp.offset) * [1, -1, 1])
    np.testing.assert_allclose(seen[0][1], vel * [1, -1, 1])
    assert (jp.thrust.leg, jp.landing.leg) == ("left", "right")
    np.testing.assert_allclose(jp.thrust.foot_rel, PlanStep.from_plan(plan, "thrust").foot_rel * [1, -1, 1])


def _first_touchdown(sm: RunningStateMachine, g: object) -> tuple[float, np.ndarray, dict[str, np.ndarray]]:
    """Start ``sm`` at the gait's TOF state and land its right foot where it planned, 0.3 m
    ahead of the CoM: the touchdown time [s], CoM [m] and feet [m]."""
    com, vel = np.array(g.tof_position), np.array(g.tof_velocity)  # type: ignore[attr-defined]
    feet = {"right": com + np.array([0.3, -0.09, -0.85]), "left": com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, com, vel, feet)
    t_td = sm.current_placement.touchdown_time
    td_com, td_vel = ballistic(com, vel, t_td)
    feet["right"] = np.array([td_com[0] + 0.3, -0.09, 0.0])
    sm.reference(t_td, td_com, td_vel, feet, {"right": True, "left": False})
    return t_td, td_com, feet


def test_the_running_state_machine_lets_the_planner_steer_at_each_liftoff(gait) -> None:
    g, spec = gait
    calls = []

    class Recording(SlipRunPlanner):
        def steer(self, index: int, leg: str, com: np.ndarray, vel: np.ndarray) -> None:
            calls.append((index, leg, float(vel[0])))

    sm = RunningStateMachine(spec, Recording(spec, energy_matching=False), placement=FootPlacement(spec))
    t_td, td_com, feet = _first_touchdown(sm, g)
    assert calls == []
    sm.reference(t_td + sm.stance_ref.duration + 1e-3, td_com, np.array([5.9, 0.0, 1.0]), feet, {"right": True, "left": False})
    assert calls == [(1, "left", 5.9)]  # before stance 1, on the next leg, with the liftoff state


def test_a_stride_trim_aims_the_next_running_stance_and_its_flight_and_not_the_jump(gait) -> None:
    """The run-up's stride trim (thirty-third session): at the liftoff before stance 3, an apex
    0.3 m ahead of the calibration's asks the next flight 1 cm lower (gain 0.1, three flights
    left); stance 3's reference aims its apex and its energy that much lower, the state
    machine hands the aim to the placement, and the thrust aims at the plan again."""
    from ljump.control.runup import RunUp

    g, spec = gait
    apexes = (math.nan, 1.7, 2.9, 4.1, 5.3, 6.5, 7.7)
    runup = RunUp(9.0, 1.3, 6, 8, apexes, trim_gain=0.1)
    jp = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=6, runup=runup)
    jp.steer(3, "left", *_flight_to_apex(4.4))
    assert jp.run.next_apex_offset == pytest.approx(-0.01, abs=1e-12) and jp.apex_offset == 0.0
    assert jp.trims == [{"index": 3, "apex_x": pytest.approx(4.4), "apex_offset": pytest.approx(-0.01)}]
    com, vel, foot = np.array([4.7, 0.0, 0.9]), np.array([6.0, 0.0, -0.8]), np.array([5.0, 0.0, 0.0])
    plain = SlipRunPlanner(spec).stance("run", 1.0, com, vel, foot)
    trimmed = jp.stance("run", 1.0, com, vel, foot)
    assert jp.apex_offset == pytest.approx(-0.01)
    assert trimmed.apex_height == pytest.approx(plain.apex_height - 0.01, abs=1e-12)
    assert trimmed.target_energy == pytest.approx(plain.target_energy - G * 0.01, abs=1e-9)
    # the placement takes the flight's apex error against the aim
    placement = FootPlacement(spec)
    apex, apex_vel = np.array([5.5, 0.0, spec.tof_height - 0.01]), np.array(spec.tof_velocity("left"))
    assert placement.tof_error("left", apex, apex_vel)[0] == pytest.approx(-0.01)
    placement.apex_offset = -0.01
    assert placement.tof_error("left", apex, apex_vel)[0] == pytest.approx(0.0, abs=1e-12)
    # the next touchdown's energy integral compares with the lower aim: a run that reached it
    # adds no deficit
    run = jp.run
    reached = SlipRunPlanner(spec)
    reached.apex_offset = -0.01
    e_before = run.energy_offset
    td = np.array([6.0, 0.0, 0.9])
    run.stance("run", 1.3, td, vel, foot + [1.2, 0, 0])
    reached.energy_offset = e_before
    reached.stance("run", 1.3, td, vel, foot + [1.2, 0, 0])
    assert run.energy_offset == pytest.approx(reached.energy_offset, abs=1e-12)
    # the thrust and the landing aim at the plan; the run-on starts untrimmed
    jp.stance("thrust", 2.0, com, vel, foot)
    assert jp.apex_offset == 0.0 and jp.run.next_apex_offset == 0.0


def test_the_state_machine_hands_the_planner_apex_aim_to_the_placement(gait) -> None:
    g, spec = gait
    planner = SlipRunPlanner(spec, energy_matching=False)
    planner.apex_offset = 0.02  # a planner whose stances aim 2 cm higher
    sm = RunningStateMachine(spec, planner, placement=FootPlacement(spec))
    assert sm.placement.apex_offset == 0.0
    _first_touchdown(sm, g)
    assert sm.placement.apex_offset == 0.02


def test_plan_step_reference_starts_at_the_robot_and_ends_on_the_plan() -> None:
    step = PlanStep.from_plan(_fake_plan(), "thrust")
    foot = np.array([10.0, 0.1, 0.0])
    com = foot + step.com_rel[0] + np.array([0.02, 0.0, 0.07])  # robot 1 cm off the plan + offset
    ref = step.reference(foot, com, np.array([0.0, 0.0, 0.06]))
    np.testing.assert_allclose(ref.at(0.0)[0], com, atol=1e-12)
    np.testing.assert_allclose(ref.at(ref.duration)[0], foot + step.com_rel[-1] + [0, 0, 0.06], atol=1e-12)


def test_jump_planner_places_the_thrust_foot_like_the_plan(gait) -> None:
    _, spec = gait
    jp = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=2)
    step = jp.thrust
    com = np.array([3.0, 0.0, step.touchdown_height + 0.1])
    vel = np.array([6.0, 0.0, 0.0])
    pl = jp.placement("thrust", "right", 1.0, com, vel)
    dt = math.sqrt(2 * 0.1 / G)
    assert pl.touchdown_time == pytest.approx(1.0 + dt)
    np.testing.assert_allclose(pl.foot[:2], (com + vel * dt)[:2] + step.foot_rel[:2], atol=1e-9)
    assert jp.placement("run", "right", 1.0, com, vel) is None


def test_half_sine_push_adds_its_velocity_and_integrates_consistently() -> None:
    from ljump.control.running import half_sine_push

    T, d = 0.1, 0.4
    assert half_sine_push(0.0, T, d) == (0.0, 0.0, 0.0)
    z, v, a = half_sine_push(T, T, d)
    assert v == pytest.approx(d) and z == pytest.approx(d * T / 2) and a == 0.0
    h = 1e-6
    for t in (0.01, 0.05, 0.093):
        z0, v0, a0 = half_sine_push(t, T, d)
        z1, v1, _ = half_sine_push(t + h, T, d)
        assert (z1 - z0) / h == pytest.approx(v0, rel=1e-4)
        assert (v1 - v0) / h == pytest.approx(a0, rel=1e-4)
    assert half_sine_push(T + 0.05, T, d)[0] == pytest.approx(d * T / 2 + d * 0.05)  # carried on


def test_aimed_stance_lifts_off_with_the_velocity_of_the_requested_apex() -> None:
    from ljump.control.running import aimed_at_apex

    com, vel, foot = _touchdown()
    st = slip_stance(com, vel, foot, 20e3, MASS)
    z_lo = st.liftoff_position[2]
    for apex in (1.0, 1.1):
        aimed = aimed_at_apex(st, apex)
        np.testing.assert_allclose(aimed.position[0], st.position[0], atol=1e-12)
        np.testing.assert_allclose(aimed.velocity[0], st.velocity[0], atol=1e-12)
        assert aimed.liftoff_velocity[2] == pytest.approx(math.sqrt(2 * G * (apex - z_lo)), abs=1e-9)
        d = aimed.liftoff_velocity[2] - st.liftoff_velocity[2]
        assert aimed.liftoff_position[2] - z_lo == pytest.approx(d * st.duration / 2, abs=1e-9)
        np.testing.assert_allclose(aimed.velocity[-1, :2], st.velocity[-1, :2], atol=1e-12)  # vertical only


def test_replanned_reference_aims_its_flight_apex() -> None:
    from ljump.control.running import predicted_apex

    com, vel, foot = _touchdown()
    energy = _energy(com, vel)
    ref = SlipStanceReference.at_touchdown(com, vel, foot, 20e3, MASS, energy, apex_height=1.05)
    p, v, _ = ref.at(ref.duration)
    z_lo = ref.trajectory.liftoff_position[2]  # the SLIP's own liftoff, before the push
    assert v[2] == pytest.approx(math.sqrt(2 * G * (1.05 - z_lo)), abs=1e-9)
    d = v[2] - ref.trajectory.liftoff_velocity[2]
    assert predicted_apex(p, v)[1][2] == pytest.approx(1.05 + d * ref.duration / 2, abs=1e-9)  # + its own rise
    plain = SlipStanceReference.at_touchdown(com, vel, foot, 20e3, MASS, energy)
    assert predicted_apex(*plain.at(plain.duration)[:2])[1][2] != pytest.approx(1.05, abs=1e-2)


def test_stance_ends_when_the_foot_has_left_the_ground_late_in_stance(gait) -> None:
    g, spec = gait
    sm = RunningStateMachine(spec, SlipRunPlanner(spec, energy_matching=False))
    td_com, td_vel = np.array(g.touchdown_position), np.array(g.touchdown_velocity)
    feet = {"right": np.array(g.foot_position), "left": td_com + np.array([-0.6, 0.09, -0.5])}
    sm.start(0.0, np.array(g.tof_position), np.array(g.tof_velocity), feet)
    t_td = sm.current_placement.touchdown_time
    sm.reference(t_td, td_com, td_vel, feet, {"right": True, "left": False})
    assert sm.phase == "stance"
    dur = sm.stance_ref.duration
    up, down = np.array([6.0, 0.0, 0.5]), np.array([6.0, 0.0, -0.5])
    off = {"right": False, "left": False}
    # early in stance (a foot-plant bounce) or with the CoM still falling: the stance goes on
    for t in np.arange(0.0, 0.02, 0.001):
        sm.reference(t_td + 0.2 * dur + t, td_com, up, feet, off)
    for t in np.arange(0.0, 0.02, 0.001):
        sm.reference(t_td + 0.7 * dur + t, td_com, down, feet, off)
    assert sm.phase == "stance"
    sm.reference(t_td + 0.74 * dur, td_com, up, feet, {"right": True, "left": False})  # contact again
    assert sm.phase == "stance"
    # late, rising, and no contact for contact_loss_time: liftoff before the reference's end
    t0 = t_td + 0.75 * dur
    for k in range(12):
        sm.reference(t0 + 1e-3 * k, td_com, up, feet, off)
    assert sm.phase == "flight" and len(sm.steps) == 1
    assert sm.steps[0].liftoff_time == pytest.approx(t0 + sm.settings.contact_loss_time, abs=1.1e-3)
    assert sm.steps[0].liftoff_time < t_td + dur


def test_landing_is_re_solved_once_from_the_apex_of_the_measured_flight(gait) -> None:
    from ljump.control.running import predicted_apex

    _, spec = gait
    jp = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=2)
    t = np.linspace(0.0, 0.12, 13)
    step = SimpleNamespace(  # a re-simulated template step (SimulatedStep's fields)
        t=t, com_position=np.c_[2.0 + 5.0 * t, 0.01 + 0 * t, 0.85 + 0.3 * t], com_velocity=np.tile([5.0, 0.0, 0.3], (13, 1)),
        grf=np.tile([0.0, 0.0, MASS * G], (13, 1)), foot_position=np.array([2.3, 0.0, 0.0]), flight_time=0.4,
    )
    calls = []

    def replan(apex: np.ndarray, velocity: np.ndarray) -> PlanStep:
        calls.append((apex, velocity))
        return PlanStep.from_step(step, "landing", "left", MASS, G)

    jp.replan_landing = replan
    com, vel = np.array([4.0, 0.0, 1.2]), np.array([5.5, 0.1, 1.0])
    for k in range(3):  # every flight tick asks for the placement; the re-solve runs once
        jp.placement("landing", "left", 0.01 * k, com, vel)
    assert len(calls) == 1 and jp.replans[-1]["step"] == "landing" and jp.replans[-1]["ok"]
    _, apex, apex_v = predicted_apex(com - jp.offset, vel, G)
    np.testing.assert_allclose(calls[0][0], apex, atol=1e-12)
    np.testing.assert_allclose(calls[0][1], apex_v, atol=1e-12)
    new = jp.landing
    assert new.leg == "left" and new.touchdown_height == pytest.approx(0.85) and new.touchdown_time == 0.4
    np.testing.assert_allclose(new.foot_rel, [0.3, -0.01, -0.85], atol=1e-12)
    np.testing.assert_allclose(new.acceleration[:, 2], 0.0, atol=1e-12)  # grf = m g: no net acceleration


def test_before_replan_is_called_once_as_each_re_solve_is_about_to_run(gait) -> None:
    """The hook comes at the thrust's re-solve (the apex: the CoM starts to fall) and the
    landing's, once each and before the re-solve; not while the thrust's guard fails (rising,
    or no ``replan``)."""
    _, spec = gait
    jp = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=2)
    calls: list[tuple[str, str]] = []  # hook and re-solve calls, in order
    seen: list[tuple[np.ndarray, np.ndarray]] = []  # the hook's CoM and velocity

    def before_replan(step: str, com: np.ndarray, vel: np.ndarray) -> None:
        calls.append(("hook", step))
        seen.append((com.copy(), vel.copy()))

    def solver(step: str) -> Callable[[np.ndarray, np.ndarray], None]:  # a re-solve that keeps the plan
        return lambda apex, velocity: calls.append(("solve", step))

    jp.before_replan = before_replan
    com = np.array([3.0, 0.0, jp.thrust.touchdown_height + 0.1])
    rising, falling = np.array([6.0, 0.0, 0.2]), np.array([6.0, 0.0, -0.1])
    jp.placement("thrust", "right", 1.0, com, falling)
    assert calls == []  # no replan: no re-solve to come
    jp.replan = solver("thrust")
    jp.placement("thrust", "right", 1.0, com, rising)
    assert calls == []  # before the apex
    for _ in range(3):
        jp.placement("thrust", "right", 1.001, com, falling)
    assert calls == [("hook", "thrust"), ("solve", "thrust")]
    np.testing.assert_array_equal(seen[0][0], com)
    np.testing.assert_array_equal(seen[0][1], falling)
    jp.replan_landing = solver("landing")
    for _ in range(3):
        jp.placement("landing", "left", 1.3, com, rising)
    assert calls[2:] == [("hook", "landing"), ("solve", "landing")]
    np.testing.assert_array_equal(seen[1][1], rising)


def test_a_before_replan_hook_may_turn_the_re_solve_off(gait) -> None:
    _, spec = gait
    jp = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=2)
    solved: list[str] = []
    jp.replan = lambda apex, velocity: solved.append("thrust")

    def drop(step: str, com: np.ndarray, vel: np.ndarray) -> None:
        jp.replan = None

    jp.before_replan = drop
    jp.placement("thrust", "right", 1.0, np.array([3.0, 0.0, 1.0]), np.array([6.0, 0.0, -0.1]))
    assert solved == [] and jp.replans == []


def _braking_stance() -> SampledStance:
    """A 0.2 s stance that brakes from 5 to 4 m/s and rises 2 cm, foot at the origin."""
    t = np.linspace(0.0, 0.2, 101)
    pos = np.c_[-0.3 + 5.0 * t - 2.5 * t**2, np.zeros_like(t), 0.85 + 0.5 * t**2]
    vel = np.c_[5.0 - 5.0 * t, np.zeros_like(t), t]
    acc = np.c_[np.full_like(t, -5.0), np.zeros_like(t), np.ones_like(t)]
    return SampledStance(t, pos, vel, acc, np.zeros(3), "landing")


def test_a_progress_indexed_stance_on_the_template_s_clock_is_the_template() -> None:
    from ljump.control.stance_reference import ProgressIndexedStance

    base = _braking_stance()
    ref = ProgressIndexedStance(base)
    for tau in np.arange(0.0, 0.2, 0.001):
        p, v, a = base.at(tau)
        ref.update(tau, p, v)
        for got, want in zip(ref.at(tau), (p, v, a)):
            np.testing.assert_allclose(got, want, atol=1e-5)
        assert ref.duration == pytest.approx(0.2, abs=1e-5)


def test_a_robot_ahead_of_its_stance_gets_the_template_s_later_phase_and_leaves_sooner() -> None:
    from ljump.control.stance_reference import ProgressIndexedStance

    base = _braking_stance()
    ref = ProgressIndexedStance(base)
    ended = None
    for tau in np.arange(0.0, 0.2, 0.001):
        p, v, _ = base.at(tau)
        p, v = p.copy(), v.copy()
        p[0] = -0.3 + 1.1 * (p[0] + 0.3)  # 10% further past the foot than the template, 10% faster
        v[0] *= 1.1
        ref.update(tau, p, v)
        if tau >= ref.duration:
            ended = tau
            break
        pr, vr, ar = ref.at(tau)
        assert pr[0] == pytest.approx(p[0], abs=2e-4)  # the reference is where the robot is
        assert vr[0] == pytest.approx(v[0], rel=1e-3)  # and moves as fast: no braking feedback
        rate = v[0] / base.at(ref._phase)[1][0]
        assert ar[2] == pytest.approx(rate**2 * 1.0, rel=1e-3)  # the template's push, sooner
    assert ended == pytest.approx(0.2 / 1.1, abs=0.003)
    # a robot behind the template keeps the clock: the reference never waits for it
    slow = ProgressIndexedStance(base)
    p, v, _ = base.at(0.05)
    slow.update(0.1, p, v)
    np.testing.assert_allclose(slow.at(0.1)[0], base.at(0.1)[0])


def test_the_state_machine_indexes_the_named_jump_stances_by_progress(gait) -> None:
    from ljump.control.stance_reference import ProgressIndexedStance

    g, spec = gait
    assert RunnerSettings().progress_stances == ()
    with pytest.raises(ConfigError, match="progress_stances='run' is not allowed"):
        RunnerSettings(progress_stances=("run",))

    class LandingFirst(SlipRunPlanner):
        """Every stance is the landing (a sampled reference), so the first touchdown is one."""

        def next_label(self, index: int) -> str:
            return "landing"

        def stance(self, label, t, com, vel, foot):  # type: ignore[no-untyped-def]
            return _braking_stance()

    def first_stance(settings: RunnerSettings) -> object:
        sm = RunningStateMachine(spec, LandingFirst(spec, energy_matching=False), placement=FootPlacement(spec),
                                 settings=settings)
        _first_touchdown(sm, g)
        return sm.stance_ref

    assert isinstance(first_stance(RunnerSettings()), SampledStance)
    assert isinstance(first_stance(RunnerSettings(progress_stances=("landing",))), ProgressIndexedStance)
    assert isinstance(first_stance(RunnerSettings(progress_stances=("thrust",))), SampledStance)


def test_the_landing_foot_reaches_further_ahead_by_landing_reach_and_the_thrust_not(gait) -> None:
    _, spec = gait
    com, vel = np.array([4.0, 0.1, 1.2]), np.array([3.0, 4.0, -0.5])  # heading (0.6, 0.8)
    plain = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=2)
    reach = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=2)
    reach.landing_reach = 0.05
    a, b = plain.placement("landing", "left", 1.0, com, vel), reach.placement("landing", "left", 1.0, com, vel)
    np.testing.assert_allclose(b.foot - a.foot, [0.03, 0.04, 0.0], atol=1e-12)
    assert b.touchdown_time == a.touchdown_time
    np.testing.assert_allclose(b.com, a.com, atol=1e-12)
    a, b = plain.placement("thrust", "right", 1.0, com, vel), reach.placement("thrust", "right", 1.0, com, vel)
    np.testing.assert_allclose(b.foot, a.foot, atol=1e-12)
    for bad in (0.5, -0.2, float("nan"), False, "0.1"):
        with pytest.raises(ConfigError, match="landing_reach"):
            dataclasses.replace(plain, landing_reach=bad)


def test_a_slip_landing_stance_is_the_running_stance_from_the_measured_touchdown(gait) -> None:
    _, spec = gait
    com, vel, foot = np.array([4.0, 0.1, 0.85]), np.array([6.2, -0.1, -1.6]), np.array([4.1, 0.05, 0.0])
    run = SlipRunPlanner(spec)
    run.energy_offset = 0.7
    slip = JumpPlanner.from_plan(_fake_plan(), run, steps_before=2, offset=0.0)
    slip.landing_stance = "slip"
    ref = slip.stance("landing", 1.0, com, vel, foot)
    p0, v0, _ = ref.at(0.0)
    np.testing.assert_allclose(p0, com, atol=1e-9)  # starts on the measured state
    np.testing.assert_allclose(v0[:2], vel[:2], atol=1e-9)
    # the same reference a running touchdown would get, but the running energy integral is
    # not fed the landing's deficit
    assert run.energy_offset == 0.7
    running = SlipRunPlanner(spec, energy_offset=0.7).slip_reference(com, vel, foot)
    np.testing.assert_allclose(ref.at(0.05)[0], running.at(0.05)[0], atol=1e-12)
    assert ref.duration == running.duration
    plan = JumpPlanner.from_plan(_fake_plan(), SlipRunPlanner(spec), steps_before=2, offset=0.0)
    assert not isinstance(plan.stance("landing", 1.0, com, vel, foot), SlipStanceReference)
    for bad in ("SLIP", "run", ""):
        with pytest.raises(ConfigError, match="landing_stance"):
            dataclasses.replace(plan, landing_stance=bad)
