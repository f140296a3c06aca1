"""The simulation loop: MuJoCo steps the humanoid, the whole-body controller sets its torques.

Honesty rules (DESIGN §7): the only inputs to the robot are the actuator torques written to
``data.ctrl`` (within their limits); the only external force is an optional test disturbance in
``data.xfrc_applied`` (:class:`Push`); the state is never reset or edited after the start.

Rates: MuJoCo steps at the model timestep (0.5 ms for ``models/humanoid.xml``); the controller
runs at ``control_rate`` (default 1 kHz, i.e. every 2nd step) and its torques are held between
ticks (zero-order hold). The controller reads the simulator's ``qpos``/``qvel`` (full-state
feedback) and which feet touch the ground (from MuJoCo's contacts, i.e. a foot-switch sensor).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import mujoco
import numpy as np

from ljump.control.controller import ControlReference, WholeBodyController
from ljump.control.state import RobotState
from ljump.errors import ConfigError
from ljump.sim.model import FOOT_CONTACT_GEOMS

_LOG = logging.getLogger(__name__)

#: contact name -> MuJoCo sole site (same name as the foot body)
FOOT_BODIES: dict[str, str] = {"right": "right_foot", "left": "left_foot"}
CONTACT_FORCE_THRESHOLD = 20.0  # [N] a foot with more normal force than this counts as touching


class Scenario(Protocol):
    """A behaviour: initial state and the per-tick reference (dm_control-style task object)."""

    name: str
    duration: float

    def initial_qpos(self, model: mujoco.MjModel) -> np.ndarray:
        """Initial ``qpos`` (the robot starts at rest)."""
        ...

    def start(self, state: RobotState) -> None:
        """Called once with the measured state at t = 0 (e.g. to anchor the CoM reference)."""
        ...

    def reference(self, t: float, state: RobotState, touching: Mapping[str, bool]) -> ControlReference:
        """Reference at time ``t`` [s] given the measured state and foot contact flags."""
        ...


@dataclass(frozen=True)
class Push:
    """A horizontal push on a body through ``xfrc_applied`` (the only allowed external force).

    Attributes:
        body: MuJoCo body name.
        force: force in world axes [N], applied at the body's CoM.
        start: onset time [s].
        duration: length of the push [s].
    """

    body: str
    force: tuple[float, float, float]
    start: float
    duration: float

    def active(self, t: float) -> bool:
        """Whether the push acts at time ``t``."""
        return self.start <= t < self.start + self.duration


@dataclass(frozen=True, eq=False)
class SimResult:
    """Time series (at the controller rate) and summary of one simulation.

    Attributes:
        scenario: scenario name.
        t: time [s], shape (N,).
        com, com_ref: measured and reference CoM [m], (N, 3).
        com_vel: measured CoM velocity [m/s], (N, 3).
        grf: per foot, ground reaction force in world axes [N], (N, 3) (from ``mj_contactForce``).
        tau: commanded actuator torques [N m], (N, nu).
        torque_limits: per actuator [N m], (nu,).
        stance: per foot, planned stance flag, (N,).
        touching: per foot, measured contact flag, (N,).
        feet: per foot, sole-site position [m], (N, 3).
        pelvis_height: pelvis z [m], (N,).
        torso_tilt: angle of the torso's z axis from the vertical [rad], (N,).
        qp_ok: QP success flag per tick, (N,).
        tick_ms: controller wall time per tick (state + build + solve) [ms], (N,).
        fell, fall_time: fall detection (pelvis too low or trunk tilted > 60 deg) and its time.
        completed: ran the full duration without falling.
        sim_time, wall_time: simulated and elapsed seconds (physics + controller, without the
            ``on_step`` hook, e.g. rendering, whose time is in ``extras["hook_time"]``);
            realtime_factor = sim / wall.
        qp_failures: number of failed QP solves (fallback torques used).
        non_foot_contacts: number of contacts seen that involve a geom other than a sole sphere.
    """

    scenario: str
    t: np.ndarray
    com: np.ndarray
    com_ref: np.ndarray
    com_vel: np.ndarray
    grf: Mapping[str, np.ndarray]
    tau: np.ndarray
    torque_limits: np.ndarray
    stance: Mapping[str, np.ndarray]
    touching: Mapping[str, np.ndarray]
    feet: Mapping[str, np.ndarray]
    pelvis_height: np.ndarray
    torso_tilt: np.ndarray
    qp_ok: np.ndarray
    tick_ms: np.ndarray
    fell: bool
    fall_time: float | None
    completed: bool
    sim_time: float
    wall_time: float
    qp_failures: int
    non_foot_contacts: int = 0
    extras: Mapping[str, object] = field(default_factory=dict)

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second (> 1: faster than real time)."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")

    @property
    def max_torque_ratio(self) -> float:
        """Peak over time and joints of |τ| / limit."""
        return float(np.max(np.abs(self.tau) / self.torque_limits)) if len(self.t) else 0.0

    def tick_stats_ms(self) -> dict[str, float]:
        """Median and 95th percentile of the controller tick [ms]."""
        if len(self.tick_ms) == 0:
            return {"median": float("nan"), "p95": float("nan")}
        return {"median": float(np.median(self.tick_ms)), "p95": float(np.percentile(self.tick_ms, 95))}

    def com_rms_error(self, t_from: float = 0.0, axis: int | None = None) -> float:
        """RMS of ``com - com_ref`` after ``t_from`` [m]; over all axes (norm) or one axis."""
        sel = self.t >= t_from
        err = self.com[sel] - self.com_ref[sel]
        if axis is not None:
            return float(np.sqrt(np.mean(err[:, axis] ** 2)))
        return float(np.sqrt(np.mean(np.sum(err**2, axis=1))))


def foot_forces(model: mujoco.MjModel, data: mujoco.MjData, foot_geoms: Mapping[str, frozenset[int]]) -> tuple[dict[str, np.ndarray], int]:
    """Per foot, the total contact force the ground exerts on it in world axes [N].

    Returns also the number of active contacts that involve any other geom (should be 0).
    """
    out = {side: np.zeros(3) for side in foot_geoms}
    others = 0
    buf = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        g1, g2 = int(con.geom1), int(con.geom2)
        side = next((s for s, ids in foot_geoms.items() if g1 in ids or g2 in ids), None)
        if side is None:
            others += 1
            continue
        mujoco.mj_contactForce(model, data, i, buf)
        # mj_contactForce gives the force in the contact frame (first row = normal, pointing
        # from geom1 to geom2) acting on geom2; flip when the foot is geom1.
        f_world = con.frame.reshape(3, 3).T @ buf[:3]
        out[side] += f_world if g2 in foot_geoms[side] else -f_world
    return out, others


def joint_stop_torques(data: mujoco.MjData) -> dict[int, float]:
    """|torque| [N m] of each joint whose range stop (MuJoCo's joint-limit constraint) is
    active in ``data``, by joint id. Not an actuator: the robot's mechanics, which the
    controller's QP may not know of (see ``ControllerGains.toe_off_margin``)."""
    out: dict[int, float] = {}
    for i in range(data.nefc):
        if data.efc_type[i] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT:
            j = int(data.efc_id[i])
            out[j] = out.get(j, 0.0) + abs(float(data.efc_force[i]))
    return out


def _tilt(data: mujoco.MjData, body_id: int) -> float:
    """Angle between the body's z axis and the world's [rad]."""
    zz = float(data.xmat[body_id].reshape(3, 3)[2, 2])
    return float(np.arccos(np.clip(zz, -1.0, 1.0)))


def records_to_result(scenario: str, rec: Mapping[str, list], per_foot: Mapping[str, Mapping[str, list]],
                      *, nu: int, torque_limits: np.ndarray, fell: bool, fall_time: float | None,
                      completed: bool, sim_time: float, wall_time: float, qp_failures: int,
                      non_foot_contacts: int, extras: dict) -> SimResult:
    """A :class:`SimResult` from the per-tick record lists of a simulation loop.

    ``rec`` holds t, com, com_ref, com_vel, tau, pelvis, tilt, ok, tick; ``per_foot`` holds
    grf, stance, touching, feet, each {foot: list}. Shared by every loop that records ticks.
    """

    def arr(key: str) -> np.ndarray:
        return np.array(rec[key])

    def feet(key: str, dtype: Any = float, width: int | None = 3) -> dict[str, np.ndarray]:
        return {s: (np.array(v, dtype=dtype).reshape(-1, width) if width else np.array(v, dtype=dtype))
                for s, v in per_foot[key].items()}

    return SimResult(
        scenario=scenario,
        t=arr("t"),
        com=arr("com").reshape(-1, 3),
        com_ref=arr("com_ref").reshape(-1, 3),
        com_vel=arr("com_vel").reshape(-1, 3),
        grf=feet("grf"),
        tau=arr("tau").reshape(-1, nu),
        torque_limits=torque_limits,
        stance=feet("stance", bool, None),
        touching=feet("touching", bool, None),
        feet=feet("feet"),
        pelvis_height=arr("pelvis"),
        torso_tilt=arr("tilt"),
        qp_ok=np.array(rec["ok"], dtype=bool),
        tick_ms=arr("tick"),
        fell=fell,
        fall_time=fall_time,
        completed=completed,
        sim_time=sim_time,
        wall_time=wall_time,
        qp_failures=qp_failures,
        non_foot_contacts=non_foot_contacts,
        extras=extras,
    )


def simulate(
    mj_model: mujoco.MjModel,
    mj_data: mujoco.MjData,
    controller: WholeBodyController,
    scenario: Scenario,
    *,
    duration: float | None = None,
    control_rate: float = 1000.0,
    pushes: tuple[Push, ...] = (),
    on_step: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
    fall_height: float = 0.55,
    stop_on_fall: bool = True,
) -> SimResult:
    """Run ``scenario`` from its initial state for ``duration`` seconds (default: its own).

    Args:
        mj_model, mj_data: the compiled humanoid (``mj_data`` is overwritten with the initial state).
        controller: the whole-body controller (its QP object persists across ticks).
        scenario: provides initial state and references.
        duration: simulated time [s].
        control_rate: controller frequency [Hz]; must divide the physics rate.
        pushes: test disturbances via ``xfrc_applied``.
        on_step: called after every physics step (e.g. a video recorder).
        fall_height: pelvis height below which the robot has fallen [m].
        stop_on_fall: end the simulation at the first fall.
    """
    dt = float(mj_model.opt.timestep)
    steps_per_tick = int(round(1.0 / (control_rate * dt)))
    if steps_per_tick < 1 or abs(steps_per_tick * dt * control_rate - 1.0) > 1e-6:
        raise ConfigError(f"control_rate {control_rate} Hz must divide the physics rate {1.0 / dt:g} Hz")
    duration = scenario.duration if duration is None else float(duration)
    n_steps = int(round(duration / dt))

    mujoco.mj_resetData(mj_model, mj_data)
    mj_data.qpos[:] = scenario.initial_qpos(mj_model)
    mj_data.qvel[:] = 0.0
    mujoco.mj_forward(mj_model, mj_data)

    foot_geoms = {
        side: frozenset(int(mj_model.geom(n).id) for n in names) for side, names in FOOT_CONTACT_GEOMS.items()
    }
    pelvis_id = int(mj_model.body("pelvis").id)
    torso_id = int(mj_model.body("torso").id)
    push_ids = {p.body: int(mj_model.body(p.body).id) for p in pushes}
    limits = np.array(mj_model.actuator_ctrlrange[:, 1], dtype=float)

    rec: dict[str, list] = {
        k: [] for k in ("t", "com", "com_ref", "com_vel", "tau", "pelvis", "tilt", "ok", "tick")
    }
    rec_grf: dict[str, list] = {s: [] for s in foot_geoms}
    rec_stance: dict[str, list] = {s: [] for s in foot_geoms}
    rec_touch: dict[str, list] = {s: [] for s in foot_geoms}
    rec_feet: dict[str, list] = {s: [] for s in foot_geoms}
    sole_sites = {s: int(mj_model.site(FOOT_BODIES[s]).id) for s in foot_geoms}
    fell, fall_time, non_foot = False, None, 0
    started = False
    hook_time = 0.0
    wall0 = time.perf_counter()
    step = 0
    for step in range(n_steps):
        t = step * dt
        if step % steps_per_tick == 0:
            grf, others = foot_forces(mj_model, mj_data, foot_geoms)
            non_foot += others
            touching = {s: bool(f[2] > CONTACT_FORCE_THRESHOLD) for s, f in grf.items()}
            tick0 = time.perf_counter()
            state = controller.measure_mujoco(mj_data.qpos, mj_data.qvel)
            state_ms = (time.perf_counter() - tick0) * 1e3
            if not started:
                scenario.start(state)
                started = True
            ref = scenario.reference(t, state, touching)
            out = controller.solve(state, ref, state_ms=state_ms)
            tick_ms = (time.perf_counter() - tick0) * 1e3
            mj_data.ctrl[:] = np.clip(out.tau, -limits, limits)
            rec["t"].append(t)
            rec["com"].append(state.com)
            rec["com_ref"].append(np.asarray(ref.com, dtype=float))
            rec["com_vel"].append(state.com_velocity)
            rec["tau"].append(mj_data.ctrl.copy())
            rec["pelvis"].append(float(mj_data.xpos[pelvis_id, 2]))
            tilt = _tilt(mj_data, torso_id)
            rec["tilt"].append(tilt)
            rec["ok"].append(out.qp_ok)
            rec["tick"].append(tick_ms)
            for s in foot_geoms:
                rec_grf[s].append(grf[s])
                rec_stance[s].append(s in ref.stance)
                rec_touch[s].append(touching[s])
                rec_feet[s].append(mj_data.site_xpos[sole_sites[s]].copy())
            if mj_data.xpos[pelvis_id, 2] < fall_height or tilt > np.pi / 3:
                if not fell:
                    fell, fall_time = True, t
                    _LOG.warning("robot fell at t = %.3f s", t)
                if stop_on_fall:
                    break
            if not np.all(np.isfinite(mj_data.qpos)):
                fell, fall_time = True, t
                _LOG.warning("simulation diverged at t = %.3f s", t)
                break
        mj_data.xfrc_applied[:] = 0.0
        for p in pushes:
            if p.active(t):
                mj_data.xfrc_applied[push_ids[p.body], :3] += np.asarray(p.force)
        mujoco.mj_step(mj_model, mj_data)
        if on_step is not None:
            hook0 = time.perf_counter()
            on_step(mj_model, mj_data)
            hook_time += time.perf_counter() - hook0
    # The real-time factor is that of physics + controller; rendering is reported apart.
    wall = time.perf_counter() - wall0 - hook_time
    sim_time = (step + 1) * dt

    return records_to_result(
        scenario.name, rec, {"grf": rec_grf, "stance": rec_stance, "touching": rec_touch,
                             "feet": rec_feet},
        nu=mj_model.nu, torque_limits=limits, fell=fell, fall_time=fall_time,
        completed=not fell and step == n_steps - 1, sim_time=sim_time, wall_time=wall,
        qp_failures=controller.qp_failures, non_foot_contacts=non_foot,
        extras={"hook_time": hook_time})
