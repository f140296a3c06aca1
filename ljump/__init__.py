"""ljump: maximum-span running long jumps for humanoid robots.

A reproduction and extension of Wensing & Orin, "Development of High-Span Running Long Jumps
for Humanoids" (ICRA 2014). Heavy dependencies (CasADi, MuJoCo, Pinocchio) are imported only by
the sub-packages that need them, so ``import ljump`` stays cheap.
"""

from __future__ import annotations

from ljump.errors import ConfigError, InfeasibleError, LjumpError, SimulationError, SolverError

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "InfeasibleError",
    "LjumpError",
    "SimulationError",
    "SolverError",
    "__version__",
]
