"""Generic NLP layer: a named-term problem builder and phase transcriptions.

Nothing here knows about long jumps. :class:`NlpProblem` holds named variables, parameters,
constraints and objective terms and solves them with IPOPT (exact Hessian); a :class:`Phase` (an
ODE with free duration) is turned into NLP terms by :class:`MultipleShooting` or
:class:`Collocation`, which return a :class:`DiscretePhase` for path constraints and
trajectories.
"""

from ljump.transcription.collocation import Collocation
from ljump.transcription.mesh import Mesh
from ljump.transcription.multiple_shooting import MultipleShooting
from ljump.transcription.phase import (
    DiscretePhase,
    Phase,
    Transcription,
    integrate_phase,
    simulate_guess,
)
from ljump.transcription.problem import NlpProblem, NlpSolution, TermResult

__all__ = [
    "Collocation",
    "DiscretePhase",
    "Mesh",
    "MultipleShooting",
    "NlpProblem",
    "NlpSolution",
    "Phase",
    "TermResult",
    "Transcription",
    "integrate_phase",
    "simulate_guess",
]
