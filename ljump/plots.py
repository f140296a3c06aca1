"""Figures: replicas of the paper's Figs 5-7 from a JumpPlan (Figs 8-9 live with the studies).

Every function takes an optional ``ax`` (or ``axes``) and returns what it drew on, so figures
can be composed; :func:`save_figures` writes the ``ljump optimize`` set atomically.
matplotlib is imported lazily with the non-interactive Agg backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ljump.jump.plan import JumpPlan

STEP_COLOURS = {"run": "0.45", "thrust": "tab:red", "landing": "tab:blue"}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _segments(plan: JumpPlan):  # type: ignore[no-untyped-def]
    for index, seg in enumerate(plan.segments):
        mask = plan.segment == index
        # join each segment to the next sample so the curve is continuous
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            continue
        idx = np.append(idx, min(idx[-1] + 1, plan.t.size - 1))
        yield seg, idx


def plot_sagittal(plan: JumpPlan, ax: Any = None) -> Any:
    """Fig. 5: CoM path in the sagittal (x, z) plane, flight dashed, legs at TD and LO."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(14, 3.8))
    for seg, idx in _segments(plan):
        ax.plot(plan.com_position[idx, 0], plan.com_position[idx, 2],
                color=STEP_COLOURS.get(seg.step, "k"),
                linestyle="--" if seg.kind == "flight" else "-", linewidth=1.5)
    for c in plan.contacts:
        colour = STEP_COLOURS.get(c.step, "k")
        for tc in (c.touchdown_time, c.liftoff_time):
            p = plan.at(tc)["com_position"]
            ax.plot([c.position[0], p[0]], [c.position[2], p[2]], color=colour, linewidth=0.8,
                    alpha=0.7)
        ax.plot(c.position[0], c.position[2], marker="^", color=colour, markersize=6)
    ax.axhline(0.0, color="k", linewidth=0.6)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    # heights exaggerated 2x (said in the title): to scale, an 18 m run is a flat line
    ax.set_ylim(-0.1, float(np.max(plan.com_position[:, 2])) + 0.2)
    ax.set_aspect(2.0, adjustable="box")
    ax.set_title(f"Long Jump 3D-SLIP, {plan.speed:g} m/s approach: CoM in the sagittal plane "
                 "(dashed: flight; z exaggerated 2x)")
    from matplotlib.lines import Line2D

    ax.legend(handles=[Line2D([], [], color=STEP_COLOURS[k], label=k) for k in STEP_COLOURS],
              loc="lower right", fontsize=8)
    return ax


def plot_velocity(plan: JumpPlan, ax: Any = None) -> Any:
    """Fig. 6: CoM velocity v_x and v_z against time, flight dashed."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 3.5))
    t0 = plan.meta.get("t_thrust_tof", 0.0)
    for seg, idx in _segments(plan):
        style = "--" if seg.kind == "flight" else "-"
        ax.plot(plan.t[idx] - t0, plan.com_velocity[idx, 0], color="tab:blue", linestyle=style)
        ax.plot(plan.t[idx] - t0, plan.com_velocity[idx, 2], color="tab:orange", linestyle=style)
    for c in plan.contacts:
        if c.step in ("thrust", "landing"):
            ax.axvspan(c.touchdown_time - t0, c.liftoff_time - t0,
                       color=STEP_COLOURS[c.step], alpha=0.12, label=f"{c.step} stance")
    ax.plot([], [], color="tab:blue", label="$v_x$")
    ax.plot([], [], color="tab:orange", label="$v_z$")
    ax.set_xlabel("time from the TOF before thrust [s]")
    ax.set_ylabel("CoM velocity [m/s]")
    ax.set_title("CoM velocity (dashed: flight)")
    ax.legend(fontsize=8, loc="center right")
    ax.grid(alpha=0.3)
    return ax


def plot_constraints(plan: JumpPlan, bounds: dict[str, Any], axes: Any = None) -> Any:
    """Fig. 7: (a) CoM height, (b) leg length |p_c - p_f|, (c) vertical GRF over the thrust
    and landing stances, with their bounds.

    ``bounds``: min_com_height, max_liftoff_leg_length, min_touchdown_leg_length,
    max_vertical_grf [SI], grf_limit ('spring' | 'total').
    """
    plt = _plt()
    if axes is None:
        _, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    t0 = plan.meta.get("t_thrust_tof", 0.0)
    stance = [i for i, s in enumerate(plan.segments) if s.kind == "stance"
              and s.step in ("thrust", "landing")]
    for i in stance:
        seg = plan.segments[i]
        idx = np.flatnonzero(plan.segment == i)
        t = plan.t[idx] - t0
        col = STEP_COLOURS[seg.step]
        axes[0].plot(t, plan.com_position[idx, 2], color=col, label=seg.step)
        axes[1].plot(t, plan.leg_length[idx], color=col, label=seg.step)
        axes[2].plot(t, plan.grf[idx, 2] / 1e3, color=col, label=f"{seg.step}: total")
        axes[2].plot(t, plan.spring_grf_z[idx] / 1e3, color=col, linestyle=":",
                     label=f"{seg.step}: spring $f_s r_z$")
    axes[0].axhline(bounds["min_com_height"], color="k", linestyle="--", label="bound")
    axes[1].axhline(bounds["max_liftoff_leg_length"], color="k", linestyle="--",
                    label="bound at LO (thrust)")
    axes[1].axhline(bounds["min_touchdown_leg_length"], color="0.5", linestyle="--",
                    label="bound at TD (landing)")
    axes[2].axhline(bounds["max_vertical_grf"] / 1e3, color="k", linestyle="--",
                    label=f"bound ({bounds['grf_limit']})")
    axes[0].set_ylabel("(a) CoM height [m]")
    axes[1].set_ylabel(r"(b) $\|p_c - p_f\|$ [m]")
    axes[2].set_ylabel("(c) vertical GRF [kN]")
    axes[2].set_xlabel("time from the TOF before thrust [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title("Constraints on the optimum (thrust and landing stances)")
    return axes


def save_figures(plan: JumpPlan, bounds: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """Write fig5_sagittal.png, fig6_velocity.png, fig7_constraints.png (atomically)."""
    from ljump.io import atomic_path

    plt = _plt()
    out = Path(out_dir)
    written = []
    for name, draw in (("fig5_sagittal.png", lambda: plot_sagittal(plan).figure),
                       ("fig6_velocity.png", lambda: plot_velocity(plan).figure),
                       ("fig7_constraints.png",
                        lambda: plot_constraints(plan, bounds)[0].figure)):
        fig = draw()
        fig.tight_layout()
        with atomic_path(out / name) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
        plt.close(fig)
        written.append(out / name)
    return written
