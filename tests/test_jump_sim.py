"""Run and run-jump-run in MuJoCo: scenes with a pit, the release state, a short steady run, a
shortened run-jump-run, and the ``ljump simulate --speed`` command.

Running is chaotic and the QP warm start is not bit-reproducible, so two runs of the same
command differ after a few steps; the assertions below are what every run so far satisfied.
"""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from ljump.errors import ConfigError  # noqa: E402
from ljump.sim.scenes import Gap, load_runway, pit_geom_ids  # noqa: E402


@pytest.fixture(autouse=True)
def _quiet() -> None:
    logging.getLogger("ljump.control.controller").setLevel(logging.ERROR)


def _ray_down(model, data, x: float) -> tuple[float, int]:
    """Height of the first surface below (x, 0, 3) and the geom hit (robot geoms excluded)."""
    geomid = np.array([-1], dtype=np.int32)
    dist = mujoco.mj_ray(model, data, np.array([x, 0.0, 3.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
    return 3.0 - dist, int(geomid[0])


def test_runway_with_a_pit_has_a_hole_the_feet_fall_into() -> None:
    gap = Gap(5.0, 2.0, depth=1.0)
    model, data = load_runway(gap)
    pit = pit_geom_ids(model)
    assert len(pit) == 1
    for x in (4.9, 7.1, 20.0, -5.0):
        z, gid = _ray_down(model, data, x)
        assert z == pytest.approx(0.0, abs=1e-9) and gid not in pit
    for x in (5.1, 6.0, 6.9):
        z, gid = _ray_down(model, data, x)
        assert z == pytest.approx(-1.0, abs=1e-9) and gid in pit
    # only the foot spheres collide with the ground boxes (same filter as the plane had)
    ground = [i for i in range(model.ngeom) if model.geom_bodyid[i] == 0]
    assert all(model.geom_contype[i] == 1 for i in ground)
    flat, flat_data = load_runway()
    assert not pit_geom_ids(flat) and _ray_down(flat, flat_data, 6.0)[0] == pytest.approx(0.0)


def test_every_ground_geom_has_the_feet_contact_parameters() -> None:
    """MuJoCo 4.2 averages a contact pair's solref and solimp (per-geom solmix is gone): only
    ground geoms with the feet's own parameters give the same contact on 4.0 and 4.2 (with the
    default floor the drop test sank 9 mm on 4.2 against 3 mm on 4.0, and the jump fell)."""
    from ljump.sim.model import FOOT_CONTACT_GEOMS

    model, _ = load_runway(Gap(5.0, 2.0, depth=1.0))
    feet = [model.geom(name).id for names in FOOT_CONTACT_GEOMS.values() for name in names]
    ground = [i for i in range(model.ngeom) if model.geom_bodyid[i] == 0]
    assert len(ground) == 3  # two runway boxes and the pit floor
    for i in ground:
        for j in feet:
            np.testing.assert_array_equal(model.geom_solref[i], model.geom_solref[j])
            np.testing.assert_array_equal(model.geom_solimp[i], model.geom_solimp[j])


@pytest.mark.parametrize(("start", "width", "depth"), [(5.0, 0.0, 1.0), (5.0, -1.0, 1.0), (5.0, 1.0, 0.0), (500.0, 1.0, 1.0)])
def test_bad_gaps_are_config_errors(start, width, depth) -> None:
    with pytest.raises(ConfigError):
        load_runway(Gap(start, width, depth))


@pytest.fixture(scope="module")
def gait():
    from ljump.sim.plans import running_gait

    return running_gait(6.0)


def test_release_state_is_in_flight_at_the_tof_with_the_gait_velocity(gait) -> None:
    from ljump.control.robot import load_pinocchio, mujoco_to_pinocchio
    from ljump.sim.jump import release_state
    import pinocchio as pin

    model, data = load_runway()
    pin_model, pin_data = load_pinocchio()
    com = np.array([0.0, 0.0, gait.tof_height + gait.com_offset])
    vel = gait.tof_velocity("right")
    qpos, qvel = release_state(model, pin_model, "right", com, vel)
    q, v = mujoco_to_pinocchio(qpos, qvel)
    pin.centerOfMass(pin_model, pin_data, q, v)
    np.testing.assert_allclose(pin_data.com[0], com, atol=1e-9)
    np.testing.assert_allclose(pin_data.vcom[0], vel, atol=1e-9)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)
    assert data.ncon == 0  # released in the air
    right, left = data.site("right_foot").xpos, data.site("left_foot").xpos
    assert right[0] > com[0] > left[0]  # lead leg forward, trailing leg behind
    assert 0.02 < right[2] < 0.3


def test_a_simulation_runs_blas_on_one_thread_and_restores_the_pool(gait) -> None:
    """Two BLAS threads made the same jittered jump differ between processes
    (ljump/sim/threads.py); inside run_simulation every loaded BLAS pool has one thread."""
    from threadpoolctl import threadpool_info

    from ljump.sim.jump import run_simulation

    def blas_threads() -> list[int]:
        return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]

    before = blas_threads()
    assert before, "numpy's BLAS is loaded, so threadpoolctl must see it"
    seen: list[list[int]] = []
    run_simulation(gait, duration=0.004, on_step=lambda m, d: seen.append(blas_threads()))
    assert seen and all(threads == [1] * len(before) for threads in seen)
    assert blas_threads() == before


@pytest.fixture(scope="module")
def short_run(gait):
    from ljump.sim.jump import run_simulation

    return run_simulation(gait, duration=1.0)


def test_short_run_takes_steps_at_speed_on_its_feet_only(short_run) -> None:
    from ljump.sim.jump import run_summary, step_speeds

    r = short_run
    assert not r.sim.fell
    assert len(r.steps) >= 4
    assert [s.leg for s in r.steps[:4]] == ["right", "left", "right", "left"]
    speeds = step_speeds(r.steps)
    assert all(5.2 < v < 6.6 for v in speeds), speeds
    assert r.sim.non_foot_contacts == 0
    doc = run_summary(r)
    for key in ("fell", "completed", "measured_span", "template_span", "steps", "approach_speed", "final_speed",
                "max_torque_ratio", "realtime_factor", "controller_tick_ms"):
        assert key in doc
    assert set(doc["steps"][0]) >= {"foot", "touchdown_time", "liftoff_time", "position"}
    assert doc["max_torque_ratio"] <= 1.0 + 1e-9
    # steps land near where the placement put them (late touchdowns land further on)
    misses = [np.linalg.norm(np.array(s.foot[:2]) - np.array(s.planned[:2])) for s in r.steps[1:]]
    assert np.median(misses) < 0.3 and max(misses) < 0.8, misses


def test_angular_momentum_is_conserved_in_every_flight(short_run) -> None:
    # Gravity acts at the CoM: with both feet off the ground only the joints' armature (0.01
    # kg m² of reflected rotor inertia each, outside the links' momentum) can change the links'
    # angular momentum about it, by 0.01 kg m² x the joint speed changes: measured <= 0.24
    # kg m²/s per flight, against 5-20 kg m²/s per stance.
    r = short_run
    air = ~(r.sim.touching["left"] | r.sim.touching["right"])
    edges = np.flatnonzero(np.diff(np.r_[0, air.astype(int), 0]))
    flights = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= 20]
    assert len(flights) >= 3
    for a, b in flights:
        k = r.angular_momentum[a + 1 : b]  # the first airborne tick can still carry a toe's last push
        assert np.max(np.abs(k - k[0])) < 0.5, (r.sim.t[a], k[0], k[-1])
    # and it is the body's momentum, not a stand-in: the stance changes it by several kg m²/s
    assert np.ptp(r.angular_momentum[:, 1]) > 3.0


def test_sim_json_steps_give_the_body_rotation_at_touchdown_and_liftoff(short_run) -> None:
    from ljump.sim.jump import run_summary

    steps = run_summary(short_run)["steps"]
    for s in steps[:-1]:
        assert np.isfinite(s["touchdown_torso_pitch"]) and np.isfinite(s["liftoff_torso_pitch"])
        assert len(s["touchdown_angular_momentum"]) == 3 and len(s["liftoff_angular_momentum"]) == 3
    # a running torso leans forward, within the fall criterion's 60 degrees
    assert all(-0.2 < s["liftoff_torso_pitch"] < np.radians(60) for s in steps[:-1])
    # the CoM as the foot lands: above the foot by about a bent leg, behind it by a step's reach
    for s in steps:
        height, behind = s["touchdown_com"][2] - s["position"][2], s["position"][0] - s["touchdown_com"][0]
        assert 0.7 < height < 1.0 and 0.0 < behind < 0.5, (height, behind)


def test_sim_json_steps_give_the_planned_touchdown_time_and_the_reference_liftoff(short_run) -> None:
    """Each step records when the placement expected its touchdown, and the velocity its stance
    reference lifted off with. The state machine refuses a contact more than
    ``early_touchdown`` before the planned time, so no touchdown is earlier than that."""
    from ljump.control.running import RunnerSettings
    from ljump.sim.jump import run_summary

    early = RunnerSettings().early_touchdown
    tick = float(np.median(np.diff(short_run.sim.t)))
    steps = run_summary(short_run)["steps"]
    for st, record in zip(steps, short_run.steps):
        late = st["touchdown_time"] - st["planned_touchdown_time"]
        assert -early - tick <= late < 0.2, late
        assert st["reference_liftoff_velocity"] == list(record.reference_liftoff_velocity)
        assert np.isfinite(st["reference_liftoff_velocity"]).all() and st["reference_liftoff_velocity"][0] > 5.0


def test_steady_running_stances_deliver_their_push(gait, short_run) -> None:
    """With the robot's CoM at the template point (``STEADY_COM_OFFSET``) the flat-footed stance
    has the leg to push to its reference's liftoff: after the release's two stances the vertical
    liftoff speed falls short of the reference's by < 0.4 m/s (median; 0.20 in this 1-s run).
    With the CoM 3 cm above it (the jump's approach) the knee's range row caps the push: 0.62
    (docs/humanoid-jump.md, eighteenth session)."""
    from ljump.sim.jump import run_summary
    from ljump.sim.plans import STEADY_COM_OFFSET

    doc = run_summary(short_run)
    assert gait.com_offset == STEADY_COM_OFFSET == doc["com_offset"]
    assert doc["proxsuite_build"] == "proxsuite.proxsuite_pywrap"  # the portable build
    steps = doc["steps"][2:]
    assert len(steps) >= 2
    shortfall = [st["reference_liftoff_velocity"][2] - st["liftoff_velocity"][2] for st in steps]
    assert float(np.median(shortfall)) < 0.4, shortfall


def test_a_com_offset_out_of_reach_is_a_config_error() -> None:
    from ljump.errors import ConfigError
    from ljump.sim.plans import running_gait

    for bad in (0.2, -0.15, float("nan")):
        with pytest.raises(ConfigError, match="com_offset"):
            running_gait(6.0, com_offset=bad)


def _stance_ankle_stop_impulse(result) -> float:
    stops = result.sim.extras["joint_stops"]
    return sum(stops.get(f"{side}_ankle_pitch", {"impulse": 0.0})["impulse"] for side in ("right", "left"))


def test_sim_json_reports_the_joint_range_stops(short_run) -> None:
    """Flat feet: late in every stance the shank leans past the ankle's 0.6 rad of
    dorsiflexion and MuJoCo's range stop holds it, with hundreds of N m the QP does not plan."""
    from ljump.sim.jump import run_summary

    stops = run_summary(short_run)["joint_stops"]
    assert set(stops) <= _joint_names()
    for d in stops.values():
        assert 0.0 < d["peak_torque"] and 0.0 < d["impulse"]
        assert d["impulse"] <= d["peak_torque"] * short_run.sim.sim_time + 1e-9
    assert max(stops[f"{side}_ankle_pitch"]["peak_torque"] for side in ("right", "left")) > 100.0
    # per step, the stance ankle's share: some stance leans on it, and no step's share exceeds
    # the run's total for that ankle
    steps = run_summary(short_run)["steps"]
    assert max(st["ankle_stop_peak"] for st in steps) > 100.0
    for st in steps:
        total = stops.get(f"{st['foot']}_ankle_pitch", {"impulse": 0.0, "peak_torque": 0.0})
        assert 0.0 <= st["ankle_stop_impulse"] <= total["impulse"] + 1e-9
        assert st["ankle_stop_peak"] <= total["peak_torque"] + 1e-9


def test_sim_json_steps_give_the_angular_impulse_the_qp_planned_and_the_robot_got(short_run) -> None:
    """Per stance, the angular momentum the QP planned to give the body against what the ground
    gave it. The yaw comes as planned; the pitch does not: in 3 s of flat-footed running the
    robot got 1.2-9.0 kg m²/s more forward pitch per stance than planned (median 3.1), and
    2.4 (-0.6-3.0) with toe-off (docs/humanoid-jump.md, sixteenth session)."""
    from ljump.sim.jump import run_summary

    steps = run_summary(short_run)["steps"]
    assert short_run.planned_angular_rate.shape == short_run.angular_momentum.shape
    for s in steps[:-1]:
        planned, delivered = np.array(s["planned_angular_impulse"]), np.array(s["delivered_angular_impulse"])
        assert planned.shape == delivered.shape == (3,) and np.all(np.isfinite(planned)) and np.all(np.isfinite(delivered))
        # the delivered change is the body's, seen from the stance's ends (the touchdown and
        # liftoff records are a tick before and the first airborne tick after it)
        change = np.array(s["liftoff_angular_momentum"]) - np.array(s["touchdown_angular_momentum"])
        np.testing.assert_allclose(delivered, change, atol=1.5)
        # the yaw comes as planned, and it is not a small number
        assert abs(planned[2] - delivered[2]) < 0.4 * abs(delivered[2]) + 1.0, (planned, delivered)
    assert max(abs(s["delivered_angular_impulse"][2]) for s in steps[:-1]) > 3.0


def test_sim_json_counts_the_recovery_qp_ticks_per_stance(short_run) -> None:
    """Ticks answered by the recovery QP are counted per stance and in all; the stances'
    counts are the run's ticks that fall inside a stance."""
    from ljump.sim.jump import run_summary

    doc = run_summary(short_run)
    flags = short_run.qp_recovered
    assert flags.shape == short_run.sim.t.shape and doc["qp_recoveries"] == int(flags.sum())
    in_stance = np.zeros_like(flags)
    for s, st in zip(short_run.steps, doc["steps"]):
        i0, i1 = short_run.tick(s.touchdown_time), short_run.tick(s.liftoff_time)
        in_stance[i0 : i1 + 1] = True
        assert st["qp_recoveries"] == int(flags[i0 : i1 + 1].sum()) >= 0
    assert sum(st["qp_recoveries"] for st in doc["steps"]) <= doc["qp_recoveries"]
    assert sum(st["qp_recoveries"] for st in doc["steps"]) == int(flags[in_stance].sum())


def test_sim_json_counts_the_fallback_ticks_per_stance(short_run) -> None:
    """A stance's ``qp_failures`` counts its ticks whose QPs (rigid and recovery) both failed,
    so that fallback torques acted; a failed tick in a flight is in no stance's count. Such a
    stance has no planned angular impulse (null in sim.json)."""
    from dataclasses import replace

    from ljump.io import to_jsonable
    from ljump.sim.jump import run_summary

    ok = np.ones(short_run.sim.t.shape, dtype=bool)
    third = short_run.steps[2]
    start = short_run.tick(third.touchdown_time)
    ok[start + 3 : start + 8] = False  # five failed ticks in the third stance
    ok[short_run.tick(third.liftoff_time) + 5] = False  # one in the flight after it
    rates = short_run.planned_angular_rate.copy()
    rates[~ok] = np.nan  # a failed tick has no planned q̈
    steps = run_summary(replace(short_run, sim=replace(short_run.sim, qp_ok=ok), planned_angular_rate=rates))["steps"]
    assert [st["qp_failures"] for st in steps] == [0, 0, 5] + [0] * (len(steps) - 3)
    # the stance with failed ticks has no planned impulse (null in sim.json); the others keep theirs
    assert all(np.isnan(steps[2]["planned_angular_impulse"]))
    assert to_jsonable(steps[2])["planned_angular_impulse"] == [None, None, None]
    assert all(np.all(np.isfinite(st["planned_angular_impulse"])) for i, st in enumerate(steps[:-1]) if i != 2)
    assert all(st["qp_failures"] == 0 for st in run_summary(short_run)["steps"]) == bool(np.all(short_run.sim.qp_ok))


def _joint_names() -> set[str]:
    from ljump.sim.model import load_mujoco

    model, _ = load_mujoco()
    return {model.joint(j).name for j in range(model.njnt)}


def test_toe_off_takes_load_off_the_ankle_stops(gait, short_run) -> None:
    """With ``toe_off_margin`` the stance foot rolls onto its toes at the ankle's stop instead
    of leaning on it: in 6-s runs the stops' impulse fell from 105 + 85 to 36 + 43 N m s (both
    with the CoM 3 cm above the template point, toe-off's steady offset). Here the flat run is
    at its own, the template point."""
    from ljump.sim.jump import run_simulation, running_gains
    from ljump.sim.plans import TOE_OFF_COM_OFFSET, running_gait

    toe_gait = running_gait(6.0, toe_off=True)
    assert toe_gait.com_offset == TOE_OFF_COM_OFFSET
    rolled = run_simulation(toe_gait, duration=1.0, gains=running_gains(toe_off=True))
    assert rolled.sim.extras["toe_off"] is True and short_run.sim.extras["toe_off"] is False
    assert not rolled.sim.fell and len(rolled.steps) >= 3
    assert _stance_ankle_stop_impulse(rolled) < 0.6 * _stance_ankle_stop_impulse(short_run)


@pytest.fixture(scope="module")
def jump_setup():
    """The humanoid's nominal jump plan at 6 m/s."""
    from ljump.sim.plans import jump_plan

    return jump_plan(6.0)


@pytest.fixture(scope="module")
def short_jump(jump_setup):
    """Run 2 steps, thrust, landing, run 2 steps on a flat runway (thrust re-solved at the apex)."""
    from ljump.sim.jump import simulate_jump

    return jump_setup, simulate_jump(6.0, steps_before=2, steps_after=2, setup=jump_setup)


def test_short_jump_goes_through_thrust_and_landing_and_runs_on(short_jump) -> None:
    setup, (r, doc) = short_jump
    labels = [s.label for s in r.steps]
    assert labels == ["run", "run", "thrust", "landing", "run", "run"]
    assert r.steps[2].leg == "right" and r.steps[3].leg == "left"
    assert not r.sim.fell and doc["jump_completed"] is True
    assert r.sim.non_foot_contacts == 0
    # the thrust was re-solved from the measured apex (its span is the one to compare with),
    # then the landing from the apex of the measured jump flight
    assert doc["replan"]["ok"] is True and doc["replan"]["board_x"] is None  # a flat runway has no board
    assert [e["step"] for e in doc["replan"]["apex"]] == ["thrust", "landing"]
    assert all(e["ok"] for e in doc["replan"]["apex"])
    assert doc["landing_replan"]["ok"] is True and len(doc["landing_replan"]["parameters"]) == 5
    assert doc["replan_wall_time"] > 0.0
    assert 2.0 < doc["template_span"] < setup.template_span + 0.3
    # a real jump: thrust foot to landing foot is well beyond a running step (~1.3 m)
    assert doc["measured_span"] > 1.5
    thrust, landing = r.steps[2], r.steps[3]
    assert landing.touchdown_time - thrust.liftoff_time > 0.15
    assert thrust.liftoff_velocity[2] > 0.8


def test_a_jump_off_the_other_leg_runs_the_mirrored_plan_and_mirrors_the_jump(short_jump) -> None:
    """The humanoid, its controller and the 3D-SLIP are mirror-symmetric, so the run started on
    the left leg thrusts off the left with the mirrored plan (and re-solves) and repeats the
    right-leg jump in the mirror: the run-up's steering relies on that."""
    from ljump.sim.jump import simulate_jump

    setup, (right, right_doc) = short_jump
    left, doc = simulate_jump(6.0, steps_before=2, steps_after=2, setup=setup, first_leg="left")
    assert [s.label for s in left.steps] == [s.label for s in right.steps]
    assert left.steps[2].leg == "left" and left.steps[3].leg == "right"
    assert not left.sim.fell and doc["jump_completed"] is True
    assert doc["template_span"] == pytest.approx(right_doc["template_span"], abs=1e-4)
    assert doc["measured_span"] == pytest.approx(right_doc["measured_span"], abs=0.01)
    for a, b in zip(left.steps[:4], right.steps[:4]):  # the feet land in the mirror, to 1 cm
        assert a.foot[0] == pytest.approx(b.foot[0], abs=0.01) and a.foot[1] == pytest.approx(-b.foot[1], abs=0.01)


@pytest.mark.parametrize(("board_after_free_foot", "free_taken"), [(0.05, True), (-0.15, False)])
def test_a_short_plan_on_the_board_gives_way_to_the_free_plan_unless_its_foot_is_late(
        jump_setup, monkeypatch, board_after_free_foot, free_taken) -> None:
    """A done-when run got a 1.143 m on-board plan (nominal 2.2 m) and fell into the pit. The
    short plan is faked here (the real one could not be repeated offline): the re-solve then
    also solves without the board, and takes that plan if its foot lands before the window's end."""
    import dataclasses

    import ljump.jump.pipeline as pipeline
    from ljump.sim.plans import BOARD_WINDOW, thrust_replanner

    setup = jump_setup
    solve = pipeline.optimize_jump
    calls = []

    def shortened_on_board(speed, config, **kw):
        res = solve(speed, config, **kw)
        calls.append(config.thrust.terms.board.x is not None)
        if calls[-1]:
            res = dataclasses.replace(res, span={**res.span, "total": 1.1})
        return res

    monkeypatch.setattr(pipeline, "optimize_jump", shortened_on_board)
    gait = setup.result.gait
    apex, velocity = np.array(gait.tof_position), np.array(gait.tof_velocity)
    free_foot = float(setup.result.thrust_sim.foot_position[0] + apex[0])
    board_x = free_foot + board_after_free_foot - BOARD_WINDOW[1]
    replan = thrust_replanner(setup, board_x=board_x)
    assert replan(apex, velocity) is not None
    assert calls == [True, False]  # the board, then the check without it
    assert replan.state["on_board"] is not free_taken
    if free_taken:
        assert replan.state["short_board_span"] == 1.1
        assert replan.state["span"] == pytest.approx(setup.template_span, rel=1e-3)
    else:  # the free foot would land 15 cm past the window's end: 10 cm into the pit
        assert replan.state["short_board_span"] is None and replan.state["span"] == 1.1


def test_a_board_beyond_a_late_run_ups_reach_is_reached_by_a_deeper_thrust(jump_setup) -> None:
    """Held 0.3 m/s slow, the robustness run-up met the thrust 0.42 m later than the board's
    calibration; at the plan's 0.85 m CoM floor no thrust puts its foot that far ahead, and the
    free plan took off 0.44 m early and fell into the pit. The re-solve now lowers the floor
    (REACH_FLOORS, highest first) until the free plan's foot lands on the board."""
    from ljump.sim.plans import BOARD_WINDOW, REACH_FLOORS, thrust_replanner

    setup = jump_setup
    gait = setup.result.gait
    apex, velocity = np.array(gait.tof_position), np.array(gait.tof_velocity)
    free_foot = float(setup.result.thrust_sim.foot_position[0] + apex[0])
    board_x = free_foot + 0.4  # the window starts 0.2 m past the nominal floor's reach
    replan = thrust_replanner(setup, board_x=board_x)
    thrust, _ = replan(apex, velocity)
    state = replan.state
    assert state["ok"] and state["on_board"] and state["reach_floor"] in REACH_FLOORS[1:]
    assert "NLP 'thrust' failed" in state["error"]  # the board at 0.85 m: out of reach (80 iterations)
    foot = float(thrust.plan_foot[0] + apex[0])  # [m, world]: the plan's TOF is at x = 0
    assert board_x + BOARD_WINDOW[0] - 1e-6 <= foot <= board_x + BOARD_WINDOW[1] + 1e-6
    assert state["span"] > setup.template_span + 0.1  # a deeper thrust also jumps further


def test_a_callers_thrust_hook_binds_the_re_solve(jump_setup) -> None:
    """``thrust_replanner(thrust_hooks=...)``: a caller's own term (here the touchdown foot at
    most 6 cm less far ahead of the CoM than the plan's) is in the re-solve's thrust NLP, and the
    re-solved plan keeps it."""
    from ljump.control.step_planners import PlanStep
    from ljump.sim.plans import thrust_replanner

    setup = jump_setup
    gait = setup.result.gait
    apex, velocity = np.array(gait.tof_position), np.array(gait.tof_velocity)
    ahead = float(PlanStep.from_plan(setup.plan, "thrust").foot_rel[0])  # [m] foot - CoM at touchdown
    hooked = []

    def foot_nearer(problem) -> None:  # type: ignore[no-untyped-def]
        hooked.append(problem.spec.name)
        problem.add_constraint("foot_nearer", lambda q: q.foot_position[0] - q.com_position[0],
                               at="touchdown", upper=ahead - 0.06)

    replan = thrust_replanner(setup, thrust_hooks=(foot_nearer,))
    thrust, _ = replan(apex, velocity)
    assert hooked == ["thrust"] and replan.state["ok"]
    assert float(thrust.foot_rel[0]) == pytest.approx(ahead - 0.06, abs=1e-6)  # active
    assert replan.state["span"] < setup.template_span


def test_a_jump_runs_its_approach_at_the_offset_it_was_tuned_behind(short_jump) -> None:
    """The thrust, landing and board were tuned behind an approach with the CoM 3 cm above the
    template point; a steady run has it at the point (see ``ljump.sim.plans``). sim.json
    records it."""
    from ljump.sim.plans import JUMP_COM_OFFSET, STEADY_COM_OFFSET

    setup, (_, doc) = short_jump
    assert setup.gait.com_offset == JUMP_COM_OFFSET == doc["com_offset"] != STEADY_COM_OFFSET


def test_the_re_solve_starts_from_the_measured_apex_at_the_plan_origin(jump_setup) -> None:
    """``apex_gait``: the plan's gait with its TOF at the measured apex's height and lateral
    offset, at x = 0 (the plan's frame), with the apex's horizontal velocity and no vertical one."""
    from ljump.sim.plans import apex_gait

    gait = apex_gait(jump_setup, np.array([7.45, -0.02, 1.07]), np.array([6.09, -0.08, -0.01]))
    assert gait.tof_position == (0.0, -0.02, 1.07)
    assert gait.tof_velocity == (6.09, -0.08, 0.0)
    plan_gait = jump_setup.result.gait
    assert gait.speed == plan_gait.speed and gait.leg == plan_gait.leg  # the rest is the plan's


@pytest.mark.parametrize("failing_builds", [1, 2])
def test_a_plan_that_cannot_be_built_is_a_failed_re_solve_not_a_crash(jump_setup, monkeypatch, failing_builds) -> None:
    """A jittered run's on-board re-solve gave a plan whose gait step could not be built
    (InfeasibleError from build_plan) and the exception ended the run. It now counts as a failed
    solve: the free re-solve is tried, and if that fails too the nominal plan is kept."""
    import ljump.jump.plan as plan_module
    from ljump.errors import InfeasibleError
    from ljump.sim.plans import thrust_replanner

    build = plan_module.build_plan
    calls = []

    def fails_first(result, **kw):
        calls.append(1)
        if len(calls) <= failing_builds:
            raise InfeasibleError("plan: gait step 1 cannot continue (faked)")
        return build(result, **kw)

    monkeypatch.setattr(plan_module, "build_plan", fails_first)
    setup = jump_setup
    gait = setup.result.gait
    apex, velocity = np.array(gait.tof_position), np.array(gait.tof_velocity)
    board_x = float(setup.result.thrust_sim.foot_position[0])
    replan = thrust_replanner(setup, board_x=board_x)
    out = replan(apex, velocity)
    assert len(calls) == 2 and "faked" in replan.state["error"]
    if failing_builds == 1:  # the board's plan failed: the free one is taken
        assert out is not None and replan.state["ok"] is True and replan.state["on_board"] is False
        assert replan.state["span"] == pytest.approx(setup.template_span, rel=1e-3)
    else:
        assert out is None and replan.state["ok"] is False


def test_landing_re_solve_from_a_low_flight_retries_without_the_warm_start(jump_setup) -> None:
    """From a flight peaking at 0.92 m the nominal landing's touchdown is out of reach: warm-
    started, IPOPT stops at iteration 0 (Invalid_Number_Detected, 21 of 656 re-solves in the
    issue-8 batches) and the run kept a landing planned for another flight. From the NLP's own
    guess it solves."""
    from ljump.jump.pipeline import apex_after
    from ljump.sim.plans import landing_replanner

    setup = jump_setup
    apex, velocity = apex_after(setup.result.thrust_sim, setup.result.config.model.g)
    replan = landing_replanner(setup)
    step = replan(np.array([apex[0], apex[1], 0.92]), velocity + np.array([1.0, 0.0, 0.0]))
    assert step is not None and replan.state["ok"] is True
    assert replan.state["warm_started"] is False and "Invalid_Number_Detected" in replan.state["error"]
    # from the nominal apex the warm start works and nothing is retried
    assert replan(apex, velocity) is not None and replan.state["warm_started"] is True
    assert replan.state["error"] is None


def test_landing_re_solve_returns_to_the_callers_target_gait(jump_setup) -> None:
    """``landing_replanner(target_gait=...)``: the landing returns to the TOF of the gait the
    caller picks from the flight's velocity (here a 6.3 m/s gait), not the plan's 6 m/s one."""
    from ljump.gait.running import solve_gait
    from ljump.jump.pipeline import apex_after
    from ljump.sim.plans import landing_replanner

    setup = jump_setup
    cfg = setup.result.config
    apex, velocity = apex_after(setup.result.thrust_sim, cfg.model.g)
    faster = solve_gait(6.3, cfg.gait, cfg.model, warm_start=setup.result.gait)
    asked = []

    def pick(flight_velocity: np.ndarray):  # type: ignore[no-untyped-def]
        asked.append(np.array(flight_velocity))
        return faster

    plain = landing_replanner(setup)(apex, velocity)
    aimed = landing_replanner(setup, target_gait=pick)(apex, velocity)
    assert len(asked) == 1 and np.array_equal(asked[0], velocity)
    # Least squares toward the faster TOF: the landing leaves a little faster and flatter. Only
    # a little (8 mm/s, 45 mm/s): the humanoid's landing sits on its bounds.
    assert aimed.velocity[-1][0] > plain.velocity[-1][0] + 0.004
    assert aimed.velocity[-1][2] < plain.velocity[-1][2] - 0.02


def test_short_jump_span_is_within_ten_percent_of_the_resolved_template(short_jump) -> None:
    # Against the re-solved plan, not the nominal 6 m/s template: after only 2 running steps
    # the approach is at 5.6-5.8 m/s (the release transient), the plan re-solved from that apex
    # is ~9% shorter than the nominal one (2.16 against 2.39 m) and the robot's span follows
    # it, so against the nominal it would pass or fail on 1% (it was an xfail that passed,
    # a test that could not fail). The full approach's span against the nominal template is
    # the done-when run's (README).
    _, (r, doc) = short_jump
    assert abs(doc["span_error"]) <= 0.10, (doc["measured_span"], doc["template_span"])


def test_simulate_speed_command_writes_sim_json_and_figures(tmp_path, capsys) -> None:
    from ljump.cli import main

    out = tmp_path / "run"
    rc = main(["simulate", "--speed", "6", "--duration", "0.5", "--out", str(out)])
    assert rc == 0, capsys.readouterr()
    doc = json.loads((out / "sim.json").read_text())
    for key in ("fell", "completed", "measured_span", "template_span", "steps", "approach_speed", "final_speed",
                "max_torque_ratio", "realtime_factor", "controller_tick_ms"):
        assert key in doc
    assert doc["completed"] is True and doc["fell"] is False
    assert set(doc["controller_tick_ms"]) == {"median", "p95"}
    for name in ("run_com_xz.png", "run_velocity.png", "sim_grf.png", "sim_torques.png"):
        assert (out / name).stat().st_size > 1000
    assert doc["toe_off"] is False and "right_ankle_pitch" in doc["joint_stops"]


def test_simulate_toe_off_records_it(tmp_path, capsys) -> None:
    from ljump.cli import main

    out = tmp_path / "toe"
    rc = main(["simulate", "--speed", "6", "--duration", "0.5", "--toe-off", "--out", str(out)])
    assert rc == 0, capsys.readouterr()
    doc = json.loads((out / "sim.json").read_text())
    assert doc["toe_off"] is True and doc["completed"] is True
    # toe-off runs at its own steady offset: with the flat feet's the toe-off runs fall
    from ljump.sim.plans import STEADY_COM_OFFSET, TOE_OFF_COM_OFFSET

    assert doc["com_offset"] == TOE_OFF_COM_OFFSET != STEADY_COM_OFFSET


def _ankle_variant(builder, tmp_path) -> str:
    """A humanoid variant with 700 N m ankle-pitch motors (models/build_humanoid.py --out)."""
    out = tmp_path / "ankles.xml"
    assert builder.main(["--torque", "ankle_pitch=700", "--out", str(out)]) == 0
    return str(out)


def test_simulate_runs_a_model_variant(humanoid_builder, tmp_path, capsys) -> None:
    """``ljump simulate --model FILE --toe-off``: a steady run on the variant completes and
    sim.json names the model and the feet. (That the variant's limits reach the simulation is
    checked by the calibration test below.)"""
    from ljump.cli import main

    variant = _ankle_variant(humanoid_builder, tmp_path)
    out = tmp_path / "run"
    rc = main(["simulate", "--speed", "6", "--duration", "0.5", "--toe-off", "--model", variant, "--out", str(out)])
    assert rc == 0, capsys.readouterr()
    doc = json.loads((out / "sim.json").read_text())
    assert doc["model_file"] == variant and doc["toe_off"] is True and doc["completed"] is True


def test_a_jump_calibrates_its_board_on_its_own_robot(humanoid_builder, jump_setup, tmp_path, monkeypatch) -> None:
    """``simulate_jump(toe_off=True, model_file=F)``: the board's calibration approach runs the
    same feet and the same robot as the jump (else the board would be another robot's)."""
    import ljump.sim.jump as jump

    seen = {}

    class Calibrated(Exception):
        pass

    def first_run(gait, **kwargs):
        mj_model = kwargs["models"][0]
        seen["margin"] = kwargs["gains"].toe_off_margin
        seen["ankle_limit"] = float(mj_model.actuator("left_ankle_pitch").ctrlrange[1])
        raise Calibrated

    monkeypatch.setattr(jump, "run_simulation", first_run)
    with pytest.raises(Calibrated):
        jump.simulate_jump(6.0, gap=1.5, setup=jump_setup, toe_off=True, model_file=_ankle_variant(humanoid_builder, tmp_path))
    assert seen == {"margin": jump.TOE_OFF_MARGIN, "ankle_limit": 700.0}


@pytest.mark.parametrize(("early", "before", "calibrated", "window"),
                         [(0, 6, 6, (6, 8)), (1, 6, 7, (6, 9)), (0, 8, 8, (8, 10)), (1, 5, 6, (5, 8))])
def test_an_early_runup_window_calibrates_the_board_later(jump_setup, monkeypatch, early, before, calibrated,
                                                          window) -> None:
    """``runup_early=N``: the board comes from an approach of ``steps_before`` + N stances, and
    the thrust may come from stance ``steps_before`` (6 by default, the issue's fewest running
    steps) to 2 after the board's."""
    import ljump.sim.jump as jump

    seen = {}

    class Planned(Exception):
        pass

    def board(setup, steps_before, *args, **kwargs):
        seen["calibrated"] = steps_before
        return jump.Board(9.0, 1.3)

    def run(gait, **kwargs):
        runup = kwargs["planner"].runup
        seen["window"] = (runup.earliest, runup.latest)
        raise Planned

    monkeypatch.setattr(jump, "approach_board", board)
    monkeypatch.setattr(jump, "run_simulation", run)
    with pytest.raises(Planned):
        jump.simulate_jump(6.0, gap=1.5, setup=jump_setup, runup_early=early, steps_before=before)
    assert seen == {"calibrated": calibrated, "window": window}
    for gap in (1.5, None):  # refused with or without a pit, before any simulation
        with pytest.raises(ConfigError, match="runup_early=-1"):
            jump.simulate_jump(6.0, gap=gap, setup=jump_setup, runup_early=-1)
        for bad in (0, 2.0, True):
            with pytest.raises(ConfigError, match=f"steps_before={bad!r} is not allowed"):
                jump.simulate_jump(6.0, gap=gap, setup=jump_setup, steps_before=bad)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--speed", "0"], "speed=0.0"),
        (["simulate", "--speed", "6", "--gap", "-1"], "gap=-1.0"),
        (["simulate", "--plan", "no/such/result.json"], "plan='no/such/result.json'"),
        (["simulate", "--scenario", "stand", "--gap", "2"], "cannot be combined"),
    ],
)
def test_simulate_running_input_errors(argv, needle, capsys) -> None:
    from ljump.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and needle in err


def test_implied_cop_recovers_the_point_a_force_acts_at() -> None:
    """A force through a known ground point has the pitch moment about the CoM that
    ``implied_cop_x`` inverts; below the force floor there is no centre of pressure."""
    from ljump.sim.stance_wrench import MIN_COP_FORCE, implied_cop_x

    com, point = np.array([0.1, 0.0, 0.9]), np.array([0.35, 0.02, 0.0])
    force = np.array([-900.0, 40.0, 3000.0])
    moment = np.cross(point - com, force)
    assert implied_cop_x(com, force, moment[1]) == pytest.approx(point[0], abs=1e-12)
    lifted = np.array([0.0, 0.0, 0.5])  # the same on ground at z = 0.5
    assert implied_cop_x(com + lifted, force, moment[1], ground_z=0.5) == pytest.approx(point[0], abs=1e-12)
    assert np.isnan(implied_cop_x(com, np.array([0.0, 0.0, 0.5 * MIN_COP_FORCE]), 0.0))


def test_stance_wrench_sums_to_the_stance_impulse_and_its_cop_lies_on_the_sole(short_run) -> None:
    """Per stance of a short run the ticks' moments sum to ``stance_angular_impulse``'s, and
    where the foot carries its weight the centre of pressure implied by the measured momentum
    change lies on the sole (corner spheres 0.11 m before and behind the sole site, radius
    0.01 m): the record's momentum, forces and positions agree with each other. The first and
    last windows are left out: there the force changes within a tick, and the one sample a tick
    records (one physics step's force) is not the tick's mean (a liftoff window gave 0.36 m).
    Windows are 15 ms for the same reason: at 10 ms one mid-stance window of the steady gait
    gave 0.131 m, its 15-ms window 0.113 m."""
    from ljump.sim.jump import stance_angular_impulse
    from ljump.sim.stance_wrench import stance_wrench

    loaded = 0
    for step in short_run.steps:
        trace = stance_wrench(short_run, step)
        planned, delivered = stance_angular_impulse(short_run, step)
        assert trace.impulses() == pytest.approx((planned[1], delivered[1]), abs=1e-9)
        assert trace.time[0] == pytest.approx(0.0, abs=short_run.tick_period)
        for row in trace.windows(0.015)[1:-1]:
            if row["force_z"] > 1500.0 and row["other_force_z"] < 1.0:
                loaded += 1
                assert abs(row["cop_ahead"]) < 0.13, (step.label, row)
    assert loaded >= 10


def test_the_foot_plant_is_the_template_leg_mass_stopping(short_jump) -> None:
    """``foot_plant``: the thrust's and the landing's references lose forward speed in their
    first 12 ms (the Long Jump 3D-SLIP stops its 14.5 kg stance-leg mass: ~0.7-0.9 m/s), a
    running stance's SLIP reference (no leg mass) little; the robot's two parts add up to its
    touchdown-to-liftoff change. A window as long as the stance is a config error."""
    from ljump.sim.stance_wrench import foot_plant

    _, (r, _) = short_jump
    by_label = {}
    for step in r.steps:
        plant = foot_plant(r, step)
        by_label.setdefault(step.label, []).append(plant)
        end = r.tick(step.liftoff_time) - 1  # the last tick of the stance's own reference
        np.testing.assert_allclose(plant.robot_plant + plant.robot_rest,
                                   r.sim.com_vel[end] - r.sim.com_vel[r.tick(step.touchdown_time)], atol=1e-12)
    for label in ("thrust", "landing"):
        assert by_label[label][0].reference_plant[0] < -0.4, (label, by_label[label][0])
    assert all(abs(p.reference_plant[0]) < 0.2 for p in by_label["run"]), by_label["run"]
    with pytest.raises(ConfigError, match="not longer than window"):
        foot_plant(r, r.steps[0], window=1.0)


def test_board_layout_moves_the_pit_and_the_window_end_together() -> None:
    """The pit's near edge stays 5 cm past the latest foot the board window allows, whatever
    the shift; a negative or non-finite shift is a one-line config error."""
    from ljump.sim.jump import GAP_MARGIN, board_layout
    from ljump.sim.plans import BOARD_WINDOW

    assert board_layout(9.0) == (9.0 + GAP_MARGIN, BOARD_WINDOW)
    pit, (lo, hi) = board_layout(9.0, 0.25)
    assert pit == pytest.approx(9.0 + GAP_MARGIN + 0.25) and lo == BOARD_WINDOW[0]
    assert pit - (9.0 + hi) == pytest.approx(GAP_MARGIN - BOARD_WINDOW[1])
    for bad in (-0.1, float("nan")):
        with pytest.raises(ConfigError, match="board_shift=.* is not allowed"):
            board_layout(9.0, bad)


def test_approach_lean_pitches_the_torso_into_the_thrust_and_not_in_a_steady_run(gait, short_run, jump_setup, short_jump) -> None:
    """``RunnerSettings.approach_lean`` reaches the controller in a run-jump-run: with 0.3 rad
    from the second stance on, the torso meets the thrust pitched further forward than in the
    same jump without it; a steady run with the setting is the run without it, bit for bit."""
    from ljump.control.running import RunnerSettings
    from ljump.sim.jump import run_simulation, simulate_jump

    lean = RunnerSettings(approach_lean=0.3, approach_lean_from=1)
    leaning, _ = simulate_jump(6.0, steps_before=2, steps_after=1, setup=jump_setup, settings=lean)

    def thrust_touchdown_pitch(result) -> float:
        thrust = next(st for st in result.steps if st.label == "thrust")
        return float(result.torso_pitch[result.tick(thrust.touchdown_time)])

    _, (plain, _) = short_jump
    assert thrust_touchdown_pitch(leaning) > thrust_touchdown_pitch(plain) + 0.05
    steady = run_simulation(gait, duration=1.0, settings=lean)
    np.testing.assert_array_equal(steady.sim.com, short_run.sim.com)


@pytest.fixture
def calibration_calls(monkeypatch):
    """``approach_board``'s calibration run replaced by one that records its ``settings`` and
    ``release_velocity`` and stops (raises ``Stop``): (the records, Stop)."""
    import ljump.sim.jump as jump_module

    seen: list[tuple[object, np.ndarray | None]] = []

    class Stop(Exception):
        pass

    def calibration_run(*args, settings=None, release_velocity=None, **kwargs):
        seen.append((settings, release_velocity))
        raise Stop

    monkeypatch.setattr(jump_module, "run_simulation", calibration_run)
    return seen, Stop


def test_the_board_is_calibrated_on_the_unperturbed_approach(jump_setup, calibration_calls) -> None:
    """An approach speed error is the run's, not the calibration's: the board stays where the
    unperturbed approach takes off, and the perturbed run meets it as it is."""
    from ljump.control.running import RunnerSettings
    from ljump.sim.jump import approach_board

    seen, stop = calibration_calls
    held = RunnerSettings(approach_speed_error=0.3, swing_height=0.3)
    with pytest.raises(stop):
        approach_board(jump_setup, settings=held)
    settings, release = seen[0]
    assert settings.approach_speed_error == 0.0 and settings.swing_height == 0.3  # the rest is the run's
    assert release is None  # released as the gait


def test_a_board_calibrated_with_the_speed_error_runs_the_perturbed_approach(jump_setup, calibration_calls) -> None:
    """``with_speed_error`` (a diagnostic): the calibration keeps the error and is released that
    much off the gait's speed, as the perturbed run is."""
    from ljump.control.running import RunnerSettings
    from ljump.sim.jump import approach_board

    seen, stop = calibration_calls
    for error in (0.0, -0.3):
        with pytest.raises(stop):
            approach_board(jump_setup, settings=RunnerSettings(approach_speed_error=error), with_speed_error=True)
    (plain, plain_release), (held, held_release) = seen
    assert plain.approach_speed_error == 0.0 and plain_release is None  # no error: the usual calibration
    assert held.approach_speed_error == -0.3
    gait = jump_setup.gait
    np.testing.assert_allclose(held_release, gait.tof_velocity(gait.leg) + np.array([-0.3, 0.0, 0.0]))
