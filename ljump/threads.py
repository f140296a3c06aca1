"""IPOPT's linear algebra on one thread: CasADi's own OpenBLAS, made visible to threadpoolctl.

CasADi's wheels ship a private OpenBLAS (``libcasadi-tp-openblas``) under MUMPS, the linear
solver inside IPOPT. :mod:`threadpoolctl` does not know that file name, so neither its limits
nor an environment variable set after the library has loaded reached it, and on the 2-core
machines ljump is measured on it ran two threads. They did no useful work: the 6 m/s thrust
collocation solve took the same wall time on one thread as on two (567 ms against 587 ms,
medians of 3, ``examples/10_stance_integrators.py --threads``) at half the CPU time (608
against 1148 ms), and with another core busy the two-thread solve took 1232 ms against 571 ms
on one (``--busy``; docs/performance.md, "IPOPT's threads"). :func:`one_thread` therefore
limits every BLAS known to threadpoolctl, CasADi's included, for the length of a solve.

The limit leaves the results' bits alone: ``ljump optimize --speed 6`` writes the same
result.json and trajectory.npz with it as without, and the humanoid's done-when jump (whose
re-solves it now covers, see :mod:`ljump.sim.threads`) the same span, 2.3839610113048035 m.
(``OPENBLAS_NUM_THREADS=1`` set before the libraries load does move the optimum's 15th
significant digit: OpenBLAS then starts another way.)
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import threadpoolctl
from threadpoolctl import threadpool_limits


class CasadiOpenBLASController(threadpoolctl.OpenBLASController):  # type: ignore[misc]
    """threadpoolctl's OpenBLAS controller, matched to CasADi's renamed copy."""

    filename_prefixes = ("libcasadi-tp-openblas",)


threadpoolctl.register(CasadiOpenBLASController)


@contextmanager
def one_thread() -> Iterator[None]:
    """Every loaded BLAS and OpenMP pool (CasADi's OpenBLAS too) on one thread inside the
    block, restored afterwards."""
    with threadpool_limits(limits=1):
        yield


__all__ = ["CasadiOpenBLASController", "one_thread"]
