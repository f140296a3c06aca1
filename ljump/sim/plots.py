"""Simulation figures: CoM vs reference, ground reaction forces, torques vs limits.

Each function takes ``ax=None`` (a new figure is made) and returns the Axes. Matplotlib is
imported lazily with the non-interactive Agg backend. :func:`save_sim_figures` writes the three
PNGs atomically (temporary name, then rename).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ljump.sim.mujoco_sim import SimResult

FIGURES = ("sim_com.png", "sim_grf.png", "sim_torques.png")


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _axes(ax: Any) -> Any:
    return _plt().subplots(figsize=(8, 4))[1] if ax is None else ax


def _shade_flight(ax: Any, r: SimResult) -> None:
    air = ~r.touching["left"] & ~r.touching["right"]
    if np.any(air):
        ax.fill_between(r.t, 0, 1, where=air, transform=ax.get_xaxis_transform(), color="0.85", lw=0, label="flight")


def plot_com(r: SimResult, ax: Any = None) -> Any:
    """Measured and reference CoM height (and x) vs time."""
    ax = _axes(ax)
    _shade_flight(ax, r)
    ax.plot(r.t, r.com_ref[:, 2], "k--", lw=1, label="z ref")
    ax.plot(r.t, r.com[:, 2], "C0", lw=1.2, label="z")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("CoM height [m]")
    ax2 = ax.twinx()
    ax2.plot(r.t, 1e3 * (r.com[:, 0] - r.com_ref[:, 0]), "C1", lw=0.8, label="x - x ref")
    ax2.set_ylabel("x error [mm]", color="C1")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{r.scenario}: CoM tracking")
    return ax


def plot_grf(r: SimResult, ax: Any = None) -> Any:
    """Vertical ground reaction force per foot and total, in body weights."""
    ax = _axes(ax)
    _shade_flight(ax, r)
    weight = 72.6 * 9.81
    for foot, c in (("left", "C0"), ("right", "C3")):
        ax.plot(r.t, r.grf[foot][:, 2], c, lw=1, label=f"{foot} Fz")
    ax.plot(r.t, r.grf["left"][:, 2] + r.grf["right"][:, 2], "k", lw=1.2, label="total Fz")
    ax.axhline(weight, color="0.5", ls=":", lw=1, label="m g")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical GRF [N] (mj_contactForce)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{r.scenario}: ground reaction forces")
    return ax


def plot_torques(r: SimResult, names: tuple[str, ...] | None = None, ax: Any = None) -> Any:
    """|τ| / limit over time for the most loaded joints (limit = 1)."""
    ax = _axes(ax)
    ratio = np.abs(r.tau) / r.torque_limits
    order = np.argsort(-ratio.max(axis=0))[:6]
    for i in order:
        label = names[i] if names is not None else f"actuator {i}"
        ax.plot(r.t, ratio[:, i], lw=0.9, label=f"{label} (peak {ratio[:, i].max():.2f})")
    ax.axhline(1.0, color="k", ls="--", lw=1, label="limit")
    ax.set_ylim(0, 1.1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|torque| / limit")
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(f"{r.scenario}: torques vs limits (six most loaded joints)")
    return ax


def save_sim_figures(r: SimResult, out: str | Path, names: tuple[str, ...] | None = None) -> list[Path]:
    """Write :data:`FIGURES` into ``out``; returns their paths."""
    from ljump.io import atomic_path

    plt = _plt()
    out = Path(out)
    paths = []
    for fname, fn in zip(FIGURES, (plot_com, plot_grf, lambda res, ax: plot_torques(res, names, ax))):
        fig, ax = plt.subplots(figsize=(8, 4))
        fn(r, ax)
        fig.tight_layout()
        target = out / fname
        with atomic_path(target) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
        plt.close(fig)
        paths.append(target)
    return paths
