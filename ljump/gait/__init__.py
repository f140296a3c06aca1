"""Steady-state 3D-SLIP running gait: periodic two-step solution and apex return map.

Import :class:`GaitSettings` from :mod:`ljump.gait.settings` (no CasADi); the solver lives in
:mod:`ljump.gait.running` and imports CasADi.
"""

from __future__ import annotations

from ljump.gait.settings import GaitSettings

__all__ = ["GaitSettings"]
