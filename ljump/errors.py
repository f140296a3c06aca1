"""Exception hierarchy of ljump.

Every error a user can cause derives from :class:`LjumpError`; the CLI turns these into a
one-line ``error: ...`` message and exit status 2 (bad input, infeasible problem) without a
traceback. Anything else is a bug and exits with status 1.
"""

from __future__ import annotations


class LjumpError(Exception):
    """Base class of all errors raised deliberately by ljump."""

    exit_status: int = 2


class ConfigError(LjumpError, ValueError):
    """A configuration key or value is unknown or out of its allowed range."""


class InfeasibleError(LjumpError):
    """An optimization problem has no feasible point (IPOPT reported infeasibility)."""


class SolverError(LjumpError):
    """A solver stopped without a usable solution (iteration limit, restoration failure, ...)."""


class SimulationError(LjumpError):
    """A simulation diverged or left its valid domain (e.g. the humanoid fell)."""
