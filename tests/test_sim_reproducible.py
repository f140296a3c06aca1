"""The same run in two processes ends in the same state, bit for bit.

ProxSuite's dense solve differs between processes in the last bits; a warm-started QP carried
that into a different iteration count, and two runs of one command then parted ways (see
:class:`ljump.control.qp.QpSolver`). The two processes get different hash seeds, so their
memory is laid out differently, as on two invocations of the command.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

RUN = """
import hashlib, logging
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
    code = RUN.format(duration=2.0)
    procs = [
        subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env={**os.environ, "PYTHONHASHSEED": str(seed)})
        for seed in (1, 2)
    ]
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err
    digests = [out.strip().splitlines()[-1] for out, _ in outs]
    assert digests[0] == digests[1]
