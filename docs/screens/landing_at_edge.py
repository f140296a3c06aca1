"""Where one jump's landing foot came down against the pit, and the landing stance tick by tick
(thirty-eighth session, docs/humanoid-jump.md): examples/05's jittered release of ``SEED``,
held ``ERR`` m/s off the gait's speed, the jump plan's config changed by ``KEY=VALUE``
settings. A landing stance that falls has no step record, so examples/07 cannot trace it;
this reads the per-tick series instead. Run from the repository root:

    python docs/screens/landing_at_edge.py 3 -0.3 model.m2=4 model.m1=68.6
"""

from __future__ import annotations

import logging
import math
import sys

import numpy as np
from batches05 import load_batches



def main(argv: list[str]) -> int:
    from ljump.config import load_config
    from ljump.control.running import RunnerSettings
    from ljump.sim.jump import simulate_jump
    from ljump.sim.plans import jump_plan
    from ljump.sim.robustness import jittered_release

    logging.disable(logging.WARNING)
    seed, error, sets = int(argv[0]), float(argv[1]), argv[2:]
    setup = jump_plan(6.0, load_config(None, sets) if sets else None)
    batches = load_batches()  # examples/05's release jitter and pit
    release = jittered_release(setup.gait, seed, batches.JITTER, error)
    result, doc = simulate_jump(6.0, gap=setup.template_span - batches.GAP_BELOW_SPAN, setup=setup, release_velocity=release,
                                settings=RunnerSettings(approach_speed_error=error))
    sim = result.sim
    landing = np.flatnonzero((np.array(result.labels) == "landing") & (np.array(result.phase) == "stance"))
    print(f"fell: {sim.fell} at {sim.fall_time}; plan {doc['template_span']:.3f} m over a {doc['gap']['width']:.3f} m pit; "
          f"the thrust foot {doc['takeoff_margin']:.3f} m before it; pit contacts {result.pit_contacts}")
    if not len(landing):
        print("no landing stance")
        return 0
    first = landing[0]
    leg = next((f for f in sim.feet if sim.touching[f][first]), next(iter(sim.feet)))
    print(f"landing touchdown at {sim.t[first]:.3f} s on the {leg} foot, its sole centre "
          f"{sim.feet[leg][first][0] - doc['gap']['end']:+.3f} m past the pit's far edge")
    print("  t [ms]  CoM - foot x, z [m]  CoM vx, vz [m/s]  torso pitch [deg]  k_y [kg m²/s]  GRF x, z [N]")
    for i in range(first, min(len(sim.t), landing[-1] + 40), 5):
        foot, force = sim.feet[leg][i], sim.grf[leg][i]
        print(f"  {1e3 * (sim.t[i] - sim.t[first]):6.0f}  {sim.com[i][0] - foot[0]:+.3f} {sim.com[i][2] - foot[2]:.3f}"
              f"        {sim.com_vel[i][0]:.2f} {sim.com_vel[i][2]:+.2f}      {math.degrees(result.torso_pitch[i]):5.1f}"
              f"             {result.angular_momentum[i][1]:+6.1f}      {force[0]:+6.0f} {force[2]:6.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
