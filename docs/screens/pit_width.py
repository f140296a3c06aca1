"""Screen: an examples/05 batch over a pit ``--below`` metres shorter than the nominal plan's
span instead of 0.6 m (examples/05's ``GAP_BELOW_SPAN``), e.g. a plan with another stance-leg
mass over main's 1.787 m pit (thirty-eighth session, docs/humanoid-jump.md). Run from the
repository root:

    python docs/screens/pit_width.py --below 0.727 -- --runs 0 --jumps 32 --approach-speed-error -0.3 --set model.m2=4 --set model.m1=68.6 --json P.json
"""

from __future__ import annotations

import argparse
import sys

from batches05 import load_batches


def main(argv: list[str]) -> int:
    """Load examples/05, set its pit's distance below the nominal span, run it with the
    arguments after ``--`` (the batch's forked workers inherit the setting)."""
    ours, rest = (argv[:argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv else (argv, [])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--below", type=float, required=True, help="the pit is the nominal span minus this [m]")
    opts = ap.parse_args(ours)
    batches = load_batches()
    batches.GAP_BELOW_SPAN = opts.below
    return int(batches.main(rest))


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
