"""ProxSuite's portable build, so that a QP's solution does not depend on where its memory lies.

ProxSuite's wheels carry three builds of the same solver: a portable one (SSE2) and two
vectorised ones (AVX2, AVX-512), and ``import proxsuite`` loads the widest the CPU runs. In the
AVX2 build the same QP, solved twice, gives solutions that differ in the last bits (3e-13
relative) depending on what the process allocated before. Most likely the solver's working
arrays are aligned to 16 bytes, not to the 32 of an AVX2 vector, so where Eigen's vector loops
start, and so the order of each sum, follows the address; the portable build's 16-byte vectors
always start aligned. (Not traced into the C++; the differences' size is that of a reordered
sum.) A running humanoid amplifies those bits. On this machine (AVX2), the 6-m/s steady run
of two fresh processes whose heaps differed by a few arrays parted at t = 2.524 s, the controller
commanding different torques from the same state; `ljump simulate --speed 6` gave one of two
runs (25 or 24 steps), and a batch's seed could depend on which runs its worker had done before.
With the portable build, 600 running QPs solved after 0, 5, 50 and 500 padding arrays gave the
same bits each time (the AVX2 build: three different results), and so did the whole 6-s run.

Cost, in five pairs of 2-s steady runs alternating the two builds in fresh processes (they
cannot share one): QP solve 0.243 against 0.254 ms (medians of the runs' medians; paired
ratio 0.99), means 0.524 against 0.486 ms (1.08: the larger QPs lose the wider vectors),
controller tick 1.39 against 1.44 ms (paired ratio 1.03). The bench's controller row (standing,
two feet in contact: a larger QP), five such pairs: tick median 1.71 against 1.55 ms (paired
ratio 1.075), real-time factor 0.51 against 0.55. A few per cent of the tick, for runs that
repeat.
"""

from __future__ import annotations

import logging
import sys
import types
from typing import Any

#: The module of ProxSuite's wheel that holds its portable (SSE2) build.
PORTABLE_BUILD = "proxsuite.proxsuite_pywrap"

_LOG = logging.getLogger(__name__)
_warned = False


def _import_portable() -> None:
    """``import proxsuite`` with its CPU check answering "no AVX2, no AVX-512", so that its
    loader picks the portable build. The stand-in check is gone again afterwards."""
    check = types.ModuleType("proxsuite.instructionset")
    check.has_AVX512F = lambda: False  # type: ignore[attr-defined]
    check.has_AVX2 = lambda: False  # type: ignore[attr-defined]
    sys.modules["proxsuite.instructionset"] = check
    try:
        import proxsuite
    finally:
        sys.modules.pop("proxsuite.instructionset", None)
    if vars(proxsuite).get("instructionset") is check:
        del proxsuite.instructionset  # type: ignore[attr-defined]


def loaded_build() -> str | None:
    """Name of the ProxSuite build this process has loaded (None: not imported yet)."""
    module = sys.modules.get("proxsuite")
    if module is None:
        return None
    build = vars(module).get("_submodule")  # recent versions (0.8.0 here) keep the loaded build here
    if getattr(build, "__name__", None) is not None:
        return str(build.__name__)
    # older ones copy its names into the package, and its module stays in sys.modules
    for name in (f"{PORTABLE_BUILD}_avx512", f"{PORTABLE_BUILD}_avx2", PORTABLE_BUILD):
        if name in sys.modules:
            return name
    return None


def load_proxqp() -> Any:
    """ProxSuite's ``proxqp`` namespace from its portable build.

    If something imported ProxSuite earlier, its build stays (one process cannot hold two);
    a vectorised one is used with a warning that runs may then not repeat bit for bit.
    """
    global _warned
    if "proxsuite" not in sys.modules:
        _import_portable()
    build = loaded_build()
    if build is None:
        raise ImportError("proxsuite loaded none of its builds (is the wheel complete?)")
    if build != PORTABLE_BUILD and not _warned:
        _warned = True
        _LOG.warning("proxsuite was imported before ljump loaded its portable build; %s is in use, "
                     "so simulations may not repeat bit for bit", build)
    return sys.modules["proxsuite"].proxqp  # type: ignore[attr-defined]


__all__ = ["PORTABLE_BUILD", "load_proxqp", "loaded_build"]
