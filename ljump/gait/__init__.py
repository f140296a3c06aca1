"""Steady-state 3D-SLIP running gait: periodic two-step solution and apex return map.

:class:`GaitSettings` (no CasADi) is imported eagerly because the config tree needs it; the
solver names are loaded on first use so ``import ljump.gait.settings`` stays cheap:

* :func:`solve_gait`, :class:`Gait` -- :mod:`ljump.gait.running`
* :func:`apex_return_map`, :func:`return_map_jacobian` -- :mod:`ljump.gait.step_map`
* :func:`foot_placement_gain` -- :mod:`ljump.gait.feedback`
"""

from __future__ import annotations

import importlib
from typing import Any

from ljump.gait.settings import GaitSettings

_LAZY: dict[str, str] = {
    "Gait": "ljump.gait.running",
    "solve_gait": "ljump.gait.running",
    "apex_return_map": "ljump.gait.step_map",
    "return_map_jacobian": "ljump.gait.step_map",
    "foot_placement_gain": "ljump.gait.feedback",
}

__all__ = ["GaitSettings", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ljump.gait' has no attribute {name!r}")
