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

#: the public Python API (ljump/api.py), resolved on first use so that ``import ljump`` does
#: not import YAML, NumPy or CasADi.
_API_NAMES = (
    "Config", "load_config", "update_config", "config_value",
    "solve_gait", "make_transcription", "build_thrust", "build_landing", "apex_after",
    "optimize",
    "constraint", "objective", "friction_cone", "max_horizontal_force", "takeoff_angle_range",
    "board", "obstacle_clearance",
    "QUANTITIES", "LOCATIONS", "StepProblem", "StepSolution", "TermReport", "Quantities",
    "JumpResult",
    "build_plan", "save_figures", "format_report", "result_dict", "format_terms",
)
__all__ += list(_API_NAMES)


def __getattr__(name: str) -> object:
    if name in _API_NAMES:
        from ljump import api

        return getattr(api, name)
    raise AttributeError(f"module 'ljump' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API_NAMES))
