"""Speed study: the optimal jump against the approach speed (3-8 m/s), from sweep records.

Four panels: span (thrust-stage estimate and footprint to footprint), the optimal takeoff-velocity
angle gamma_LO, the thrust stance time and the horizontal speed lost in the thrust step (approach
v_x minus v_x at liftoff). The paper (Section III-C) and human data say the optimal gamma_LO
rises as the approach speed falls.
"""

from __future__ import annotations

from typing import Any, Sequence

#: (summary key, label, unit) of the per-speed rows
COLUMNS = (("span_thrust_estimate", "span (thrust-stage estimate)", "m"),
           ("span_total", "span (footprint to footprint)", "m"),
           ("takeoff_angle_deg", "optimal takeoff angle", "deg"),
           ("takeoff_speed", "takeoff speed", "m/s"),
           ("stance_time", "thrust stance time", "s"),
           ("speed_lost", "horizontal speed lost", "m/s"))


def speed_summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """rows: [{speed, <COLUMNS keys>...}] of the successful cases sorted by speed; angle_rises_
    as_speed_falls: whether gamma_LO decreases strictly with speed; failed: [speeds]."""
    rows = []
    for r in records:
        if r.get("status") != "ok":
            continue
        sm = r["summary"]
        rows.append({"speed": float(r["speed"]), **{k: sm.get(k) for k, _, _ in COLUMNS}})
    rows.sort(key=lambda row: row["speed"])
    angles = [row["takeoff_angle_deg"] for row in rows]
    return {"rows": rows,
            "angle_rises_as_speed_falls": all(b < a for a, b in zip(angles, angles[1:])),
            "failed": sorted(float(r["speed"]) for r in records if r.get("status") != "ok")}


def plot_speed_study(records: Sequence[dict[str, Any]]) -> Any:
    """2 x 2 panels against the approach speed."""
    import matplotlib.pyplot as plt

    s = speed_summary(records)
    rows = s["rows"]
    v = [row["speed"] for row in rows]
    fig, axes = plt.subplots(2, 2, figsize=(8.0, 6.0), sharex=True, layout="constrained")

    def series(key: str) -> tuple[list[float], list[float]]:
        pts = [(row["speed"], row[key]) for row in rows if row[key] is not None]
        return [p[0] for p in pts], [p[1] for p in pts]

    ax = axes[0, 0]
    ax.plot(*series("span_thrust_estimate"), "o-", color="tab:red", ms=4,
            label="thrust-stage estimate (optimized)")
    ax.plot(*series("span_total"), "s--", color="tab:blue", ms=3.5, lw=1,
            label="footprint to footprint")
    ax.set_ylabel("span [m]")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    ax.plot(*series("takeoff_angle_deg"), "o-", color="tab:purple", ms=4,
            label=r"optimal $\gamma_{LO}$")
    ax.set_ylabel(r"takeoff-velocity angle $\gamma_{LO}$ [deg]")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    ax.plot(*series("stance_time"), "o-", color="tab:green", ms=4, label="thrust stance time")
    ax.set_ylabel("stance time [s]")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.plot(*series("speed_lost"), "o-", color="tab:orange", ms=4,
            label=r"approach $v_x$ $-$ liftoff $v_x$")
    ax.set_ylabel("horizontal speed lost [m/s]")
    ax.legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("approach speed [m/s]")
    title = "Speed study: optimal running long jump vs approach speed"
    if s["failed"]:
        title += f" (failed: {', '.join(f'{x:g}' for x in s['failed'])} m/s)"
    fig.suptitle(title, fontsize=11)
    del v
    return fig
