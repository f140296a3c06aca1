"""Wall time of one humanoid thrust re-solve (free, from the plan's own TOF) and of the plan it
builds, for the ljump on ``sys.path`` (thirty-seventh session, docs/humanoid-jump.md). Compare
two trees by alternating them in one shell, e.g. with ``git worktree add /tmp/old REV``:

    for i in 1 2 3; do for t in /tmp/old .; do PYTHONPATH=$t python docs/screens/replan_time.py; done; done
"""

from __future__ import annotations

import json
import logging
import time

import numpy as np

import ljump
from ljump.jump.plan import build_plan
from ljump.sim.plans import jump_plan, thrust_replanner


def main() -> int:
    logging.disable(logging.WARNING)
    setup = jump_plan(6.0, None)
    replan = thrust_replanner(setup)
    apex = np.array(setup.result.gait.tof_position, float)
    velocity = np.array(setup.result.gait.tof_velocity, float)
    replan(apex, velocity)  # the first solve builds and caches the problems
    resolve, plan = [], []
    for _ in range(3):
        start = time.perf_counter()
        replan(apex, velocity)
        resolve.append(time.perf_counter() - start)
        start = time.perf_counter()
        build_plan(setup.result, steps_before=0, steps_after=0)
        plan.append(time.perf_counter() - start)
    print(json.dumps({"ljump": ljump.__file__, "re-solve [s]": float(np.median(resolve)),
                      "build_plan without gait steps [s]": float(np.median(plan)),
                      "span [m]": replan.state["span"]}))  # type: ignore[attr-defined]
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
