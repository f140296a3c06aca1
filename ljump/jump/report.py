"""``result.json`` (DESIGN section 8) and the Table IV-style text report of a JumpResult."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ljump.jump.pipeline import JumpResult
from ljump.jump.simulate import SimulatedStep
from ljump.jump.step import StepSolution

#: the paper's Table IV and headline numbers at 6 m/s, for side-by-side reports.
PAPER_TABLE_IV = {
    "thrust": {"theta": 28.8, "phi": -12.3, "l_td": 0.89, "k_s": 16.5, "b_a": 0.16},
    "landing": {"theta": 24.8, "phi": -14.4, "l_td": 0.97, "k_s": 14.4, "b_a": -0.01},
}
PAPER_SPAN = 4.12  # [m]
PAPER_SENSITIVITIES = {"liftoff_leg_length": 9.7, "min_com_height": -4.8}  # [m/m]


def takeoff_angle(velocity: np.ndarray) -> float:
    """Angle of the CoM velocity above the horizontal [rad]."""
    v = np.asarray(velocity, dtype=float)
    return float(math.atan2(v[2], math.hypot(v[0], v[1])))


def step_dict(sol: StepSolution, sim: SimulatedStep, spec_p_hip: Any, grf_limit: str) -> dict[str, Any]:
    """One step of result.json; physical values from the adaptive re-simulation."""
    p = sol.parameters
    bounded = sim.peak_vertical_grf_spring if grf_limit == "spring" else sim.peak_vertical_grf_total
    return {
        "theta": p.theta, "phi": p.phi, "l_td": p.l_td, "k_s": p.k_s, "b_a": p.b_a,
        "p_hip": list(spec_p_hip),
        "tof_position": sim.start_position, "tof_velocity": sim.start_velocity,
        "foot_position": sim.foot_position, "stance_time": sim.stance_time,
        "touchdown_position": sim.touchdown_position, "touchdown_velocity": sim.touchdown_velocity,
        "liftoff_position": sim.liftoff_position, "liftoff_velocity": sim.liftoff_velocity,
        "takeoff_angle": takeoff_angle(sim.liftoff_velocity),
        "max_vertical_grf": bounded,
        "peak_vertical_grf_total": sim.peak_vertical_grf_total,
        "peak_vertical_grf_spring": sim.peak_vertical_grf_spring,
        "min_com_height": sim.min_com_height,
        "liftoff_leg_length": sim.liftoff_leg_length,
        "touchdown_leg_length": sim.touchdown_leg_length,
        "liftoff_lateral_velocity": float(sim.liftoff_velocity[1]),
        "constraints": {n: {"value": t.value, "lower": _finite(t.lower), "upper": _finite(t.upper),
                            "active": t.active, "multiplier": t.multiplier, "at": t.at}
                        for n, t in sol.terms.items() if t.kind != "objective"},
        "objectives": {n: t.value for n, t in sol.terms.items() if t.kind == "objective"},
        "solver": {"status": sol.status, "success": sol.success, "iterations": sol.iterations,
                   "solve_time": sol.solve_time, "build_time": sol.build_time,
                   "transcription": None},
    }


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def result_dict(result: JumpResult) -> dict[str, Any]:
    """The result.json document (SI units, radians, world frame)."""
    from ljump.config import to_dict

    cfg = result.config
    m = cfg.model
    thrust = step_dict(result.thrust, result.thrust_sim, cfg.gait.p_hip(cfg.gait.stance_leg),
                       cfg.thrust.grf_limit)
    other = "left" if cfg.gait.stance_leg == "right" else "right"
    landing = step_dict(result.landing, result.landing_sim, cfg.gait.p_hip(other),
                        cfg.thrust.grf_limit)
    for step in (thrust, landing):
        step["solver"]["transcription"] = result.transcription
    landing["final_tof_position"] = result.final_tof_position
    landing["final_tof_velocity"] = result.final_tof_velocity
    landing["tof_error"] = result.tof_error
    accuracy = {step: {name: {"nlp": a, "resimulated": b, "error": e}
                       for name, (a, b, e) in acc.entries.items()}
                for step, acc in result.accuracy.items()}
    return {
        "speed": result.speed,
        "model": {"m1": m.m1, "m2": m.m2, "r2": m.r2, "k2": m.k2, "d2": m.d2, "c2": m.c2,
                  "g": m.g, "damper_epsilon": m.damper_epsilon},
        "gait": result.gait.to_dict(),
        "thrust": thrust,
        "landing": landing,
        "span": result.span,
        "sensitivities": result.sensitivities,
        "accuracy": accuracy,
        "conventions": {"grf_limit": cfg.thrust.grf_limit,
                        "m2_touchdown_velocity": cfg.conventions.m2_touchdown_velocity,
                        "leg_twist": cfg.conventions.leg_twist,
                        "thrust_leg": cfg.gait.stance_leg,
                        "span": "footprint to footprint (thrust foot to landing foot), "
                                "from the adaptive re-simulation"},
        "timings": result.timings,
        "config": to_dict(cfg),
    }


def format_report(result: JumpResult) -> str:
    """Human-readable report: Table IV, spans, constraints, sensitivities, solver lines."""
    lines: list[str] = []
    add = lines.append
    g = result.gait
    add(f"ljump optimize: {result.speed:g} m/s approach, transcription {result.transcription}, "
        f"grf_limit {result.config.thrust.grf_limit}")
    add("")
    add(f"gait TOF: z {g.tof_position[2]:.4f} m, v [{g.tof_velocity[0]:.4f}, "
        f"{g.tof_velocity[1]:+.4f}, {g.tof_velocity[2]:+.4f}] m/s; touchdown height "
        f"{g.touchdown_height:.4f} m, touchdown span {g.touchdown_span:.4f} m")
    add("")
    add("Table IV   theta [deg]  phi [deg]  l_TD [m]  k_s [kN/m]  b_a [m/rad]  stance [s]")
    for name, sol in (("thrust", result.thrust), ("landing", result.landing)):
        p = sol.parameters
        add(f"{name:<9} {math.degrees(p.theta):11.2f} {math.degrees(p.phi):10.2f} "
            f"{p.l_td:9.4f} {p.k_s / 1e3:11.3f} {p.b_a:12.4f} {sol.stance_time:11.4f}")
        ref = PAPER_TABLE_IV[name]
        add(f"  (paper) {ref['theta']:11.1f} {ref['phi']:10.1f} {ref['l_td']:9.2f} "
            f"{ref['k_s']:11.1f} {ref['b_a']:12.2f}")
    add("")
    s = result.span
    add(f"span: takeoff {s['takeoff']:.4f} + flight {s['flight']:.4f} + touchdown "
        f"{s['touchdown']:.4f} = total {s['total']:.4f} m  (thrust-stage estimate "
        f"{s['thrust_estimate']:.4f} m; paper {PAPER_SPAN} m)")
    ts = result.thrust_sim
    add(f"takeoff: angle {math.degrees(takeoff_angle(ts.liftoff_velocity)):.2f} deg, speed "
        f"{np.linalg.norm(ts.liftoff_velocity):.3f} m/s, v_x {ts.liftoff_velocity[0]:.3f} "
        f"(approach {g.tof_velocity[0]:.3f}), v_z {ts.liftoff_velocity[2]:.3f} m/s")
    add(f"peak vertical GRF (thrust): spring {ts.peak_vertical_grf_spring / 1e3:.3f} kN, "
        f"total {ts.peak_vertical_grf_total / 1e3:.3f} kN (passive foot-plant peak included)")
    add(f"landing returns to the gait TOF with error {result.tof_error:.2e}")
    add("")
    for name, sol in (("thrust", result.thrust), ("landing", result.landing)):
        add(f"{name} constraints (* = active)        value        lower        upper   multiplier")
        for tname, t in sol.terms.items():
            if t.kind == "objective":
                continue
            mark = "*" if t.active else " "
            add(f"  {mark} {tname:<30} {t.value:12.6g} {_fmt(t.lower)} {_fmt(t.upper)} "
                f"{t.multiplier:12.4g}")
        add("")
    add("sensitivities of the span (thrust step), d span / d bound:")
    for name, value in result.sensitivities.items():
        note = ""
        if name in PAPER_SENSITIVITIES:
            note = f"   (paper {PAPER_SENSITIVITIES[name]:+.1f} m/m)"
        add(f"  {name:<30} {value:+10.4f}{_unit(name)}{note}")
    add("")
    for name, sol in (("thrust", result.thrust), ("landing", result.landing)):
        add(f"solver {name}: {sol.status}, {sol.iterations} iterations, solve {sol.solve_time:.3f} s, "
            f"build {sol.build_time:.3f} s")
    worst = {k: v.max_error() for k, v in result.accuracy.items()}
    add("re-simulation (adaptive Radau, rtol 1e-10), max relative discretization error: "
        + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    return "\n".join(lines)


def _fmt(x: float) -> str:
    return f"{x:12.6g}" if math.isfinite(x) else f"{'-':>12}"


def _unit(name: str) -> str:
    """Unit of d span / d bound: metres of span per unit of the bounded quantity."""
    if "grf" in name or "friction" in name or "force" in name:
        return " m/N"
    if name.startswith("bound.k_s"):
        return " m/(N/m)"
    if name.startswith("bound.theta") or name.startswith("bound.phi") or "angle" in name:
        return " m/rad"
    return " m/m"
