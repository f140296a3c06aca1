"""The ``sim.json`` document of a run (DESIGN §8 keys plus the run's extras): per-step speeds,
each stance's body rotation, ankle stop, recovery ticks and angular impulse, from a
:class:`~ljump.sim.run_record.RunResult`. Units SI (m, s, N m, kg m²/s).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ljump.control.proxqp_backend import loaded_build
from ljump.control.running import StepRecord
from ljump.sim.run_record import RunResult


def step_speeds(steps: tuple[StepRecord, ...]) -> list[float]:
    """Mean forward CoM speed from each touchdown to the next [m/s]."""
    out = []
    for a, b in zip(steps[:-1], steps[1:]):
        dt = b.touchdown_time - a.touchdown_time
        out.append((b.touchdown_com[0] - a.touchdown_com[0]) / dt if dt > 0 else float("nan"))
    return out


def _body_state(result: RunResult, step: StepRecord) -> dict[str, Any]:
    """sim.json step keys of the body's rotation (empty for a run recorded without them): torso
    pitch [rad] and centroidal angular momentum [kg m²/s] as the foot lands (the tick before
    the touchdown was seen) and as the body leaves the ground (the first tick after the
    stance with both feet off it)."""
    if len(result.torso_pitch) == 0:
        return {}
    ticks = {"touchdown": max(result.tick(step.touchdown_time) - 1, 0), "liftoff": result.airborne_tick(step.liftoff_time)}
    out: dict[str, Any] = {}
    for event, i in ticks.items():
        if i is not None:
            out[f"{event}_torso_pitch"] = float(result.torso_pitch[i])
            out[f"{event}_angular_momentum"] = result.angular_momentum[i].tolist()
    return out


def _ankle_stop(result: RunResult, step: StepRecord) -> dict[str, Any]:
    """sim.json step keys of the stance ankle's range stop from touchdown to liftoff: its peak
    torque [N m] and impulse [N m s] (empty for a run recorded without them)."""
    if len(result.ankle_stop_torque) == 0:
        return {}
    torque = result.ankle_stop_torque[result.stance_ticks(step), 0 if step.leg == "right" else 1]
    return {"ankle_stop_peak": float(torque.max(initial=0.0)), "ankle_stop_impulse": float(torque.sum() * result.tick_period)}


def stance_angular_impulse(result: RunResult, step: StepRecord) -> tuple[np.ndarray, np.ndarray]:
    """Change of the centroidal angular momentum over ``step``'s stance ticks [kg m²/s], world
    axes: ``(planned, delivered)``. Planned: the sum of the QP's planned rates
    (:attr:`RunResult.planned_angular_rate`) times the tick; delivered: the robot's measured
    momentum after the stance's last tick minus before its first. Only the ground's moment
    about the CoM changes the momentum, so a difference is wrench the robot did not get as
    planned (the QP's model: a rigid flat or toe-line contact, the controller's masses), and a
    large planned change is spin the controller chose (docs/humanoid-jump.md, sixteenth
    session). NaN where the record lacks the rates, or a stance tick's QP failed."""
    nan = np.full(3, np.nan)
    if len(result.planned_angular_rate) == 0 or len(result.angular_momentum) == 0:
        return nan, nan.copy()
    ticks = result.stance_ticks(step)
    planned = result.planned_angular_rate[ticks].sum(axis=0) * result.tick_period
    after = min(ticks.stop, len(result.angular_momentum) - 1)
    delivered = result.angular_momentum[after] - result.angular_momentum[ticks.start]
    return planned, delivered


def _angular_impulse(result: RunResult, step: StepRecord) -> dict[str, Any]:
    """sim.json step keys ``planned_angular_impulse`` and ``delivered_angular_impulse``
    (:func:`stance_angular_impulse`; empty for a run recorded without the rates)."""
    if len(result.planned_angular_rate) == 0:
        return {}
    planned, delivered = stance_angular_impulse(result, step)
    return {"planned_angular_impulse": planned.tolist(), "delivered_angular_impulse": delivered.tolist()}


def _qp_recoveries(result: RunResult, step: StepRecord) -> dict[str, Any]:
    """sim.json step keys ``qp_recoveries``: controller ticks from touchdown to liftoff answered
    by the recovery QP (the rigid QP infeasible; empty for a run recorded without them), and
    ``qp_failures``: those where the recovery QP failed too and fallback torques acted."""
    if len(result.qp_recovered) == 0:
        return {}
    ticks = result.stance_ticks(step)
    return {"qp_recoveries": int(np.count_nonzero(result.qp_recovered[ticks])),
            "qp_failures": int(np.count_nonzero(~np.asarray(result.sim.qp_ok, dtype=bool)[ticks]))}


def run_summary(
    result: RunResult,
    *,
    template_span: float | None = None,
    measured_span: float | None = None,
    skip_steps: int = 2,
) -> dict[str, Any]:
    """The ``sim.json`` document of a run (DESIGN §8 keys and run extras).

    ``approach_speed`` / ``final_speed`` are mean step speeds over the first / last half of the
    steps after the first ``skip_steps`` (the release transient).
    """
    from ljump.sim.metrics import summary

    doc = summary(result.sim)
    speeds = step_speeds(result.steps)
    usable = speeds[skip_steps:] if len(speeds) > skip_steps else speeds
    half = max(len(usable) // 2, 1)
    doc["scenario"] = "run" if template_span is None else "jump"
    doc["approach_speed"] = float(np.mean(usable[:half])) if usable else None
    doc["final_speed"] = float(np.mean(usable[-half:])) if usable else None
    doc["template_span"] = template_span
    doc["measured_span"] = measured_span
    doc["steps"] = [
        {
            "foot": s.leg,
            "touchdown_time": s.touchdown_time,
            "planned_touchdown_time": s.planned_touchdown_time,  # [s] the placement's prediction
            "liftoff_time": s.liftoff_time,
            "position": list(s.foot),
            "label": s.label,
            "planned_position": list(s.planned),
            "touchdown_com": list(s.touchdown_com),  # [m] the robot's CoM as the foot landed
            "touchdown_velocity": list(s.touchdown_velocity),
            "liftoff_velocity": list(s.liftoff_velocity),
            # [m/s] what the stance reference lifted off with: the robot falls short of its
            # vertical component when the QP's ground force drops to its floor late in a
            # flat-footed stance (docs/humanoid-jump.md, fourteenth session)
            "reference_liftoff_velocity": list(s.reference_liftoff_velocity),
            **_body_state(result, s),
            **_ankle_stop(result, s),
            **_qp_recoveries(result, s),
            **_angular_impulse(result, s),
        }
        for s in result.steps
    ]
    # ticks answered by the recovery QP (joint ranges softened): a degraded solve, not a failure
    doc["qp_recoveries"] = int(np.count_nonzero(result.qp_recovered))
    doc["step_speeds"] = speeds
    # realtime_factor: simulated time / wall time of the control loop and physics, without the
    # video and the thrust and landing re-solves (whose wall time is this key) [s]
    doc["replan_wall_time"] = float(result.sim.extras.get("replan_time", 0.0))
    doc["pit_contacts"] = int(result.pit_contacts)
    doc["joint_stops"] = result.sim.extras.get("joint_stops", {})
    doc["toe_off"] = bool(result.sim.extras.get("toe_off", False))
    # [m] the robot's CoM above the template point in the running stances (ljump.sim.plans)
    doc["com_offset"] = result.sim.extras.get("com_offset")
    # which of ProxSuite's builds solved the QPs: the vectorised ones' last bits move with the
    # heap, the portable one's do not (ljump.control.proxqp_backend)
    doc["proxsuite_build"] = loaded_build()
    lateral = [s.touchdown_com[1] for s in result.steps]
    doc["lateral_drift"] = float(np.max(np.abs(lateral))) if lateral else None
    return doc


__all__ = ["run_summary", "stance_angular_impulse", "step_speeds"]
