"""Where the thrust leg's hip is relative to the robot CoM, at the thrust's apex (the re-solve)
and at its touchdown, beside the plan's foot (thirty-seventh session, docs/humanoid-jump.md).

    python docs/screens/hip_at_thrust.py SEED SPEED_ERROR     # e.g. 21 -0.3 (held slow), 0 0

One examples/05 jump: jittered release ``SEED``, approach held ``SPEED_ERROR`` [m/s] off.
"""

from __future__ import annotations

import contextlib
import logging
import math
import sys
from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np

import ljump.sim.jump as sim_jump
from batches05 import load_batches
from ljump.control.running import RunnerSettings
from ljump.sim.plans import jump_plan
from ljump.sim.robustness import jittered_release


def hips_from_com(m: mujoco.MjModel, d: mujoco.MjData) -> dict[str, np.ndarray]:
    """Each hip site minus the robot CoM [m, world]."""
    return {leg: d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_hip")] - d.subtree_com[0]
            for leg in ("right", "left")}


def main(argv: list[str]) -> int:
    seed, error = int(argv[0]), float(argv[1])
    logging.disable(logging.WARNING)
    seen: dict[str, Any] = {}
    history: list[tuple[float, dict[str, np.ndarray]]] = []
    load_models, thrust_replanner = sim_jump.load_models, sim_jump.thrust_replanner

    def loading(*args: Any, **kwargs: Any) -> Any:
        mj_model, mj_data, pin_model = load_models(*args, **kwargs)
        seen.update(model=mj_model, data=mj_data)
        return mj_model, mj_data, pin_model

    def replanner(*args: Any, **kwargs: Any) -> Any:
        first = thrust_replanner(*args, **kwargs)

        def replan(apex: np.ndarray, velocity: np.ndarray) -> Any:
            seen["apex"] = (seen["data"].time, hips_from_com(seen["model"], seen["data"]))
            out = first(apex, velocity)
            if out is not None:
                seen["foot_rel"] = out[0].foot_rel.copy()
            return out

        replan.state = first.state  # type: ignore[attr-defined]
        return replan

    @contextlib.contextmanager
    def recording(*_: Any, **__: Any) -> Iterator[Any]:
        yield lambda m, d: history.append((d.time, hips_from_com(m, d)))

    sim_jump.load_models, sim_jump.thrust_replanner, sim_jump.frame_hooks = loading, replanner, recording
    setup = jump_plan(6.0, None)
    batches = load_batches()  # examples/05's release jitter and pit
    _, doc = sim_jump.simulate_jump(6.0, gap=setup.template_span - batches.GAP_BELOW_SPAN, setup=setup,
                                    settings=RunnerSettings(approach_speed_error=error),
                                    release_velocity=jittered_release(setup.gait, seed, batches.JITTER, error))
    thrust = next(s for s in doc["steps"] if s["label"] == "thrust")
    leg, touchdown = thrust["foot"], thrust["touchdown_time"]
    t_apex, at_apex = seen["apex"]
    at_touchdown = min(history, key=lambda row: abs(row[0] - touchdown))[1]
    print(f"seed {seed}, speed error {error:+g} m/s: completed {doc['jump_completed']}; thrust on the {leg} leg, "
          f"torso pitched {math.degrees(thrust['touchdown_torso_pitch']):.1f} deg at its touchdown")
    print(f"  hip - CoM at the apex ({t_apex:.3f} s): x {at_apex[leg][0]:+.3f} z {at_apex[leg][2]:+.3f} m")
    print(f"  hip - CoM at the touchdown ({touchdown:.3f} s): x {at_touchdown[leg][0]:+.3f} z {at_touchdown[leg][2]:+.3f} m")
    print(f"  the plan's foot - CoM at the touchdown: x {seen['foot_rel'][0]:+.3f} z {seen['foot_rel'][2]:+.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
