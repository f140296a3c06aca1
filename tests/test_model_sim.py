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
    index = simmodel.MjIndex.of(m)
    limits = index.torque_limit
    non_foot = 0
    max_pen = 0.0
    for _ in range(int(round(seconds / m.opt.timestep))):
        # the actuators clip ctrl to ctrlrange themselves; clipping here keeps the test honest
        d.ctrl[:] = np.clip(2000.0 * (target[7:] - d.qpos[7:]) - 50.0 * d.qvel[6:], -limits, limits)
        mujoco.mj_step(m, d)
        non_foot += simmodel.non_foot_contacts(m, d)
        for c in d.contact[: d.ncon]:
            max_pen = max(max_pen, -float(c.dist))
    feet = simmodel.foot_contacts(m, d, index)
    return {
        "grf_z": float(sum(f.force[2] for f in feet.values())),
        "grf_xy": float(np.linalg.norm(sum(f.force[:2] for f in feet.values()))),
        "points": float(sum(f.points for f in feet.values())),
        "weight": float(np.sum(m.body_mass) * -m.opt.gravity[2]),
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
    # at rest the feet carry the weight, pushed up by the ground
    assert r["points"] == 8.0
    assert r["grf_z"] == pytest.approx(r["weight"], rel=0.02)
    assert r["grf_xy"] < 0.02 * r["weight"]
