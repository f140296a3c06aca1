"""examples/05 as a module, for the screens in this folder that run its batches with a patch."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def load_batches() -> ModuleType:
    """examples/05_simulation_batches.py, loaded and registered as ``batches05`` (its dataclasses
    and the batch's forked workers find it by that name). A patch made to ljump before its
    ``main`` runs reaches every worker."""
    spec = importlib.util.spec_from_file_location("batches05", ROOT / "examples" / "05_simulation_batches.py")
    assert spec is not None and spec.loader is not None
    batches = importlib.util.module_from_spec(spec)
    sys.modules["batches05"] = batches
    spec.loader.exec_module(batches)
    return batches
