"""Screen: a thrust re-solve that never lowers its CoM floor for a late run-up
(``ljump.sim.plans.REACH_FLOORS`` emptied), run as an examples/05 batch (thirty-eighth
session, docs/humanoid-jump.md). Run from the repository root:

    python docs/screens/no_reach_floors.py -- --runs 0 --jumps 32 --approach-speed-error -0.3 --set model.m2=4 --set model.m1=68.6 --json N.json
"""

from __future__ import annotations

import sys

import ljump.sim.plans as plans
from batches05 import load_batches


def main(argv: list[str]) -> int:
    """Empty the floors (read by ``thrust_replanner`` at each re-solve; the batch's forked
    workers inherit it), then run examples/05 with the arguments after ``--``."""
    plans.REACH_FLOORS = ()
    rest = argv[argv.index("--") + 1:] if "--" in argv else argv
    return int(load_batches().main(rest))


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
