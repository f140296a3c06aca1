"""The humanoid behaves sanely in MuJoCo: held by PD torques it stands on its feet only."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ljump.sim import model as simmodel


def hold_pose(drop: float, seconds: float = 0.5) -> dict[str, float]:
    """Start `drop` m above the standing pose, hold the joints with clipped PD torques."""
    m, d = simmodel.load_mujoco()
    target = simmodel.standing_qpos(m, knee=0.3)
    d.qpos[:] = target
    d.qpos[2] += drop
    mujoco.mj_forward(m, d)
    feet = simmodel.foot_contact_geom_ids(m)
    limits = simmodel.MjIndex.of(m).torque_limit
    non_foot = 0
    max_pen = 0.0
    for _ in range(int(round(seconds / m.opt.timestep))):
        # the actuators clip ctrl to ctrlrange themselves; clipping here keeps the test honest
        d.ctrl[:] = np.clip(2000.0 * (target[7:] - d.qpos[7:]) - 50.0 * d.qvel[6:], -limits, limits)
        mujoco.mj_step(m, d)
        for c in d.contact[: d.ncon]:
            if c.geom1 not in feet and c.geom2 not in feet:
                non_foot += 1
            max_pen = max(max_pen, -float(c.dist))
    return {
        "finite": float(np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))),
        "non_foot": float(non_foot),
        "max_pen": max_pen,
        "ncon": float(d.ncon),
        "z": float(d.qpos[2]),
        "z_target": float(target[2]),
        "speed": float(np.linalg.norm(d.qvel)),
    }


@pytest.mark.parametrize("drop", [0.0, 0.2])
def test_pd_held_stance_touches_the_floor_with_the_feet_only(drop: float) -> None:
    r = hold_pose(drop)
    assert r["finite"] == 1.0
    assert r["non_foot"] == 0.0
    assert r["ncon"] == 8.0  # all corners of both feet down at the end
    # a stiff runner's contact: millimetres even after a 0.2 m drop onto rigid PD legs
    assert r["max_pen"] < 5e-3
    assert r["z"] == pytest.approx(r["z_target"], abs=0.03)
    assert r["speed"] < 0.5
