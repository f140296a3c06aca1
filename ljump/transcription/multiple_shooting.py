"""Direct multiple shooting with a free phase duration.

NLP variables are the (scaled) states at the N+1 mesh nodes. Each interval k is integrated by
one SX function ``F(x_k, p, h_k)`` (explicit RK with substeps), called for all intervals at once
through ``F.map(N)``; the defects ``F(x_k) - x_{k+1}`` and ``x_0 - x0(params)`` are equality
constraints scaled by the state scale. Interval lengths are ``h_k = duration * fraction_k``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ljump.errors import ConfigError
from ljump.transcription.integrators import INTEGRATORS, step_function
from ljump.transcription.mesh import Mesh, resolve_mesh
from ljump.transcription.phase import DiscretePhase, FloatArray, Phase

if TYPE_CHECKING:
    from ljump.transcription.problem import NlpProblem, NlpSolution

IntervalHook = Callable[[ca.Function], ca.Function]
"""Replaces a per-interval function before it is mapped (e.g. by a code-generated,
compiled equivalent with the same signature)."""

DEFAULT_INTERVALS = 40


def check_intervals(intervals: int | None, mesh: Mesh | Sequence[float] | None, default: int) -> Mesh:
    """Resolve (intervals, mesh) into a Mesh; both given and inconsistent is an error."""
    resolved = resolve_mesh(intervals if intervals is not None else default, mesh)
    if intervals is not None and mesh is not None and resolved.intervals != intervals:
        raise ConfigError(
            f"intervals={intervals} but the mesh has {resolved.intervals} intervals"
        )
    return resolved


class MultipleShooting:
    """Multiple shooting: ``MultipleShooting(intervals=40, integrator='rk4', substeps=2, mesh=None)``.

    Args:
        intervals: number of shooting intervals N (default 40; implied by ``mesh`` if given).
        integrator: 'rk4', 'rk2' or 'euler' (explicit, fixed step).
        substeps: integrator steps per interval (explicit RK4 on stiff dynamics needs steps
            below ~2/rate: prefer a graded ``mesh`` to resolve a stiff start).
        mesh: a :class:`Mesh` or interval fractions; None = uniform.
        parallelization: CasADi map mode, 'serial' (default), 'unroll', 'thread' or 'openmp'.
        interval_hook: optional replacement of the per-interval function (code generation).
    """

    def __init__(
        self,
        intervals: int | None = None,
        integrator: str = "rk4",
        substeps: int = 2,
        mesh: Mesh | Sequence[float] | None = None,
        *,
        parallelization: str = "serial",
        interval_hook: IntervalHook | None = None,
    ) -> None:
        if integrator not in INTEGRATORS:
            raise ConfigError(f"integrator '{integrator}' not allowed; use one of {INTEGRATORS}")
        if substeps < 1:
            raise ConfigError(f"substeps must be >= 1, got {substeps}")
        self.mesh = check_intervals(intervals, mesh, DEFAULT_INTERVALS)
        self.integrator = integrator
        self.substeps = int(substeps)
        self.parallelization = parallelization
        self.interval_hook = interval_hook

    def __repr__(self) -> str:
        return (f"MultipleShooting(intervals={self.mesh.intervals}, integrator='{self.integrator}'"
                f", substeps={self.substeps})")

    @property
    def label(self) -> str:
        """Short description for result files, e.g. 'multiple_shooting(rk4x2, N=40)'."""
        return f"multiple_shooting({self.integrator}x{self.substeps}, N={self.mesh.intervals})"

    def discretize(self, problem: NlpProblem, phase: Phase) -> DiscretePhase:
        """Add the phase's node states and defect constraints to ``problem``."""
        phase.validate()
        nx, n_int = phase.nx, self.mesh.intervals
        scale = phase.scale_vector()
        fractions = self.mesh.array
        step = step_function(phase.dynamics, self.integrator, self.substeps)
        interval_fn = self.interval_hook(step) if self.interval_hook else step

        x_name = f"{phase.name}.x"
        states = problem.variable(x_name, (nx, n_int + 1), scale=scale)
        params = ca.repmat(ca.MX(phase.params), 1, n_int)
        lengths = phase.duration * ca.DM(fractions).T
        (ends,) = problem.map_block(
            interval_fn, n_int, [states[:, :-1], params, lengths], self.parallelization
        )
        problem.constraint(
            f"{phase.name}.initial", states[:, 0] - ca.MX(phase.x0), lower=0.0, upper=0.0,
            scale=scale, kind="defect",
        )
        problem.constraint(
            f"{phase.name}.dynamics", ends - states[:, 1:], lower=0.0, upper=0.0,
            scale=scale, kind="defect",
        )

        breaks = self.mesh.breakpoints
        fine = step_function(phase.dynamics, self.integrator, 1)

        def sampler(solution: NlpSolution, samples: int) -> tuple[FloatArray, FloatArray]:
            nodes = solution.value(states)
            p = solution.value(phase.params).reshape(-1) if phase.np_ else np.zeros(0)
            duration = float(solution.value(phase.duration).reshape(-1)[0])
            # Re-integrate each interval from its NLP node with at least as many steps as the
            # NLP used, so the samples show the integrator's trajectory between nodes.
            per_sample = max(1, -(-self.substeps // samples))
            ts: list[float] = []
            xs: list[FloatArray] = []
            for k in range(n_int):
                h = duration * fractions[k] / samples
                x = nodes[:, k]
                for i in range(samples):
                    ts.append(duration * breaks[k] + i * h)
                    xs.append(np.asarray(x, dtype=float).reshape(-1))
                    for _ in range(per_sample):
                        x = np.array(fine(x, p, h / per_sample)).reshape(-1)
            ts.append(duration)
            xs.append(nodes[:, -1])
            return np.asarray(ts), np.asarray(xs)

        def guess_setter(prob: NlpProblem, fn: Callable[[FloatArray], FloatArray]) -> None:
            prob.set_guess(x_name, fn(breaks))

        discrete = DiscretePhase(
            phase=phase,
            fractions=fractions,
            node_states=states,
            point_taus=breaks,
            point_states=states,
            point_kinds=np.array(["node"] * (n_int + 1)),
            sampler=sampler,
            interval_function=interval_fn,
            state_variables=(x_name,),
            guess_setter=guess_setter,
            problem=problem,
        )
        discrete.set_state_guess(problem)
        return discrete
