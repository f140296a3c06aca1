"""The figures of ``ljump simulate``: the humanoid's CoM against the template's stance
reference (x-z plane and velocities, :data:`RUN_FIGURES`) beside the GRF and torque figures of
:func:`ljump.sim.plots.save_sim_figures`. Matplotlib with the Agg backend, atomic writes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ljump.sim.run_record import RunResult


RUN_FIGURES = ("run_com_xz.png", "run_velocity.png")


def save_run_figures(result: RunResult, out: str | Path) -> list[Path]:
    """Template vs humanoid CoM in the x-z plane and CoM velocities vs time (two PNGs), plus the
    GRF and torque figures of :func:`ljump.sim.plots.save_sim_figures`; atomic writes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ljump.control.robot import JOINT_NAMES as NAMES
    from ljump.io import atomic_path
    from ljump.sim.plots import save_sim_figures

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = result.sim
    stance = np.array([p == "stance" for p in result.phase]) if result.phase else np.zeros(len(s.t), bool)
    paths = []
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ref = np.where(stance[:, None], s.com_ref, np.nan)
    ax.plot(s.com[:, 0], s.com[:, 2], "C0", lw=1.2, label="humanoid CoM")
    ax.plot(ref[:, 0], ref[:, 2], "k--", lw=1, label="template (stance reference)")
    for st in result.steps:
        ax.plot(st.foot[0], 0.0, "^", color="C3" if st.leg == "right" else "C2", ms=5)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("CoM: template vs humanoid (triangles: footprints)")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    with atomic_path(out / RUN_FIGURES[0]) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    paths.append(out / RUN_FIGURES[0])
    fig, axes = plt.subplots(3, 1, figsize=(10, 6), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("vx", "vy", "vz"))):
        ax.plot(s.t, s.com_vel[:, k], "C0", lw=1, label="humanoid")
        axes[k].set_ylabel(f"{name} [m/s]")
    vref = np.gradient(s.com_ref, s.t, axis=0) if len(s.t) > 2 else np.zeros_like(s.com_ref)
    for k in range(3):
        axes[k].plot(s.t, np.where(stance, vref[:, k], np.nan), "k--", lw=0.8, label="template (stance)")
    axes[0].legend(loc="lower right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("CoM velocity")
    fig.tight_layout()
    with atomic_path(out / RUN_FIGURES[1]) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    paths.append(out / RUN_FIGURES[1])
    paths += save_sim_figures(s, out, NAMES)
    return paths


__all__ = ["RUN_FIGURES", "save_run_figures"]
