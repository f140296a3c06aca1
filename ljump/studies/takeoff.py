"""Takeoff-angle (paper Fig. 8) and takeoff-velocity (Fig. 9) studies, from sweep records.

Fig. 8: the thrust optimization repeated with the takeoff-velocity angle gamma_LO fixed
(``takeoff_angle_deg``), span against gamma_LO, the unconstrained optimum marked.
Fig. 9: the maximal takeoff speed |v_LO| at each fixed gamma_LO (``thrust.objective:
takeoff_speed``) for two approach speeds, over contours of the estimated flight span
(2/g) v_x v_z = |v|^2 sin(2 gamma) / g, with the span-optimal takeoff state of each speed.

Records are the dicts of ``cases/<id>.json`` (:mod:`ljump.studies.worker`); failed cases are
skipped in the curves and counted in the legend.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

G = 9.81  # [m/s^2], for the flight-span estimate of Fig. 9 (as in the paper)


def _ok(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in records if r.get("status") == "ok"]


def _angle_input(record: dict[str, Any]) -> float | None:
    """The fixed gamma_LO of a case [deg], None if the angle was free."""
    inputs = record.get("inputs") or {}
    if "takeoff_angle_deg" in inputs:
        return inputs["takeoff_angle_deg"]
    over = record.get("overrides") or {}
    lo, hi = over.get("thrust.min_takeoff_angle"), over.get("thrust.max_takeoff_angle")
    return math.degrees(lo) if lo is not None and lo == hi else None


def _objective(record: dict[str, Any]) -> str:
    return (record.get("overrides") or {}).get("thrust.objective", "span")


def _span(record: dict[str, Any], key: str) -> float | None:
    value = (record.get("summary") or {}).get(key)
    return None if value is None else float(value)


def fig8_summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Numbers of the takeoff-angle study.

    constrained: [(gamma_LO [deg], thrust-stage span estimate [m], total span [m] or None)];
    best_constrained: the constrained case with the largest estimate; unconstrained: the free
    optimum's (gamma_LO, estimate, total); interior: whether the largest constrained estimate
    lies strictly inside the swept range; failed: number of failed cases.
    """
    rows = []
    free = None
    for r in _ok(records):
        angle = _angle_input(r)
        entry = (float(r["summary"]["takeoff_angle_deg"]), _span(r, "span_thrust_estimate"),
                 _span(r, "span_total"))
        if angle is None:
            free = entry
        else:
            rows.append((float(angle), entry[1], entry[2]))
    rows.sort()
    best = max(rows, key=lambda row: row[1] or -math.inf) if rows else None
    interior = bool(best is not None and rows[0][0] < best[0] < rows[-1][0])
    return {"constrained": rows, "best_constrained": best, "unconstrained": free,
            "interior": interior, "failed": sum(r.get("status") != "ok" for r in records),
            "speeds": sorted({float(r["speed"]) for r in records})}


def plot_fig8(records: Sequence[dict[str, Any]]) -> Any:
    """Span against the fixed takeoff-velocity angle, the free optimum starred."""
    import matplotlib.pyplot as plt

    s = fig8_summary(records)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    rows = s["constrained"]
    if rows:
        ax.plot([r[0] for r in rows], [r[1] for r in rows], "o-", color="tab:red", ms=4,
                label="span, thrust-stage estimate (optimized)")
        tot = [(r[0], r[2]) for r in rows if r[2] is not None]
        if tot:
            ax.plot(*zip(*tot), "s--", color="tab:blue", ms=3.5, lw=1,
                    label="span, footprint to footprint (after landing step)")
    if s["unconstrained"] is not None:
        a, est, total = s["unconstrained"]
        ax.plot([a], [est], "*", color="k", ms=15, zorder=5,
                label=f"unconstrained optimum: {a:.1f} deg, {est:.2f} m")
        if total is not None:
            ax.plot([a], [total], "*", color="tab:blue", mec="k", ms=12, zorder=5)
    speeds = ", ".join(f"{v:g}" for v in s["speeds"])
    title = f"Fig. 8: span vs takeoff-velocity angle, {speeds} m/s approach"
    if s["failed"]:
        title += f" ({s['failed']} case(s) failed)"
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(r"takeoff-velocity angle $\gamma_{LO}$ [deg]")
    ax.set_ylabel("span [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower center")
    return fig


def fig9_summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Numbers of the takeoff-velocity study, per approach speed [m/s]:

    frontier: [(gamma_LO [deg], max |v_LO| [m/s], (2/g) v_x v_z [m])] of the takeoff-speed
    cases; falling: whether max |v_LO| decreases monotonically with gamma_LO; peak: the frontier
    point of highest speed, falling_above_peak: whether it decreases beyond; best_estimate: the
    frontier point with the largest (2/g) v_x v_z (the graphical optimum of the contours);
    optimum: the span-optimal case's (gamma_LO, |v_LO|, (2/g) v_x v_z, span estimate).
    """
    out: dict[str, Any] = {}
    for r in _ok(records):
        speed = f"{float(r['speed']):g}"
        entry = out.setdefault(speed, {"frontier": [], "optimum": None})
        sm = r["summary"]
        point = (float(sm["takeoff_angle_deg"]), float(sm["takeoff_speed"]),
                 2.0 / G * float(sm["liftoff_vx"]) * float(sm["liftoff_vz"]))
        if _objective(r) == "takeoff_speed" and _angle_input(r) is not None:
            entry["frontier"].append(point)
        elif _objective(r) == "span" and _angle_input(r) is None:
            entry["optimum"] = (*point, _span(r, "span_thrust_estimate"))
    for entry in out.values():
        entry["frontier"].sort()
        speeds = [p[1] for p in entry["frontier"]]
        entry["falling"] = all(b < a for a, b in zip(speeds, speeds[1:]))
        peak = max(range(len(speeds)), key=speeds.__getitem__, default=None)
        entry["peak"] = None if peak is None else entry["frontier"][peak]
        entry["falling_above_peak"] = peak is not None and all(
            b < a for a, b in zip(speeds[peak:], speeds[peak + 1:]))
        entry["best_estimate"] = max(entry["frontier"], key=lambda p: p[2], default=None)
    return {"speeds": out, "failed": sum(r.get("status") != "ok" for r in records)}


def plot_fig9(records: Sequence[dict[str, Any]]) -> Any:
    """Maximal takeoff speed against gamma_LO per approach speed, flight-span contours."""
    import matplotlib.pyplot as plt
    import numpy as np

    s = fig9_summary(records)
    fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
    colours = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]
    angles = [p[0] for e in s["speeds"].values() for p in e["frontier"]]
    speeds = [p[1] for e in s["speeds"].values() for p in e["frontier"]]
    for e in s["speeds"].values():
        if e["optimum"] is not None:
            angles.append(e["optimum"][0])
            speeds.append(e["optimum"][1])
    if angles:
        a_lo, a_hi = min(angles) - 3.0, max(angles) + 3.0
        v_lo, v_hi = min(speeds) - 0.3, max(speeds) + 0.3
        ga, vv = np.meshgrid(np.linspace(max(a_lo, 0.5), a_hi, 200), np.linspace(v_lo, v_hi, 200))
        flight = vv**2 * np.sin(2 * np.radians(ga)) / G
        levels = sorted({round(float(lvl), 2) for lvl in np.linspace(flight.min(), flight.max(),
                                                                     9)[1:-1]})
        cs = ax.contour(ga, vv, flight, levels=levels, colors="0.6", linewidths=0.8)
        ax.clabel(cs, fmt="%.2f m", fontsize=7)
        ax.plot([], [], color="0.6", lw=0.8, label=r"contours of $(2/g)\,v_x v_z$ [m]")
    for colour, (speed, e) in zip(colours, s["speeds"].items()):
        if e["frontier"]:
            ax.plot([p[0] for p in e["frontier"]], [p[1] for p in e["frontier"]], "o-",
                    color=colour, ms=4, label=f"{speed} m/s approach: maximal takeoff speed")
        if e["optimum"] is not None:
            a, v, d, _ = e["optimum"]
            ax.plot([a], [v], "*", color=colour, mec="k", ms=14, zorder=5,
                    label=f"{speed} m/s span optimum: {a:.1f} deg, {v:.2f} m/s")
            # the contour through the optimum: tangency means the frontier touches it here
            g_line = np.linspace(max(a - 12, 1.0), a + 12, 100)
            ax.plot(g_line, np.sqrt(d * G / np.sin(2 * np.radians(g_line))), ":", color=colour,
                    lw=1.2)
    if angles:
        ax.set_xlim(a_lo, a_hi)
        ax.set_ylim(v_lo, v_hi)
    if any(e["optimum"] is not None for e in s["speeds"].values()):
        ax.plot([], [], ":", color="0.2", lw=1.2, label="contour through each span optimum")
    title = "Fig. 9: maximal takeoff speed vs takeoff-velocity angle"
    if s["failed"]:
        title += f" ({s['failed']} case(s) failed)"
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(r"takeoff-velocity angle $\gamma_{LO}$ [deg]")
    ax.set_ylabel(r"takeoff speed $|v_{LO}|$ [m/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper right")
    return fig
