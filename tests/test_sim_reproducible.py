"""The same run in two processes ends in the same state, bit for bit.

ProxSuite's vectorised builds solve to last bits that depend on where the solver's arrays lie
(:mod:`ljump.control.proxqp_backend`); a warm-started QP carried that into a different
iteration count, and two runs of one command then parted ways (see
:class:`ljump.control.qp.QpSolver`). The two processes get different hash seeds and a different
number of padding arrays allocated before the run, so their memory is laid out differently, as
on two invocations of the command or two runs in one worker of a batch.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

RUN = """
import hashlib, logging
import numpy as np
padding = [np.full(1000 + 37 * k, 1.0) for k in range({padding})]
logging.disable(logging.WARNING)
from ljump.control.robot import load_pinocchio
from ljump.sim.jump import run_simulation, running_gains
from ljump.sim.plans import running_gait
from ljump.sim.scenes import load_runway

mj_model, mj_data = load_runway(None)
pin_model, _ = load_pinocchio()
run_simulation(running_gait(6.0), duration={duration}, models=(mj_model, mj_data, pin_model),
               gains=running_gains(False))
print(hashlib.sha256(mj_data.qpos.tobytes() + mj_data.qvel.tobytes()).hexdigest())
"""


@pytest.mark.slow
def test_a_run_repeats_bit_for_bit_in_another_process() -> None:
    # 2 s of running: with warm-started QPs, four processes (hash seeds 1-4) ended in four
    # different states; cold-started, in one. At 0.5 s the warm-started ones still agreed.
    # Cold-started on ProxSuite's AVX2 build, 3 and 5 padding arrays ended this 3-s run in
    # another state than 0, 20, 50 and 500 did (six processes); in another script's 6-s run
    # such a heap difference parted the runs at t = 2.524 s (the torques of one tick differed
    # from the same state). On the portable build all six ended in one state.
    procs = [
        subprocess.Popen([sys.executable, "-c", RUN.format(duration=3.0, padding=padding)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env={**os.environ, "PYTHONHASHSEED": str(seed)})
        for seed, padding in ((1, 0), (2, 5))
    ]
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err
    digests = [out.strip().splitlines()[-1] for out, _ in outs]
    assert digests[0] == digests[1]
