"""The record of a run (or run-jump-run) simulation: the series, the stances as the state
machine saw them, and per-tick extras (torso pitch, angular momentum, ankle stops, the QP's
planned spin), with helpers that map times to ticks. Written by
:func:`ljump.sim.jump.run_simulation`; read by :mod:`ljump.sim.run_summary` (sim.json),
:mod:`ljump.sim.stance_wrench` and the figures. Units SI, world frame.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ljump.control.running import StepRecord
from ljump.sim.mujoco_sim import SimResult


@dataclass(frozen=True, eq=False)
class RunResult:
    """A run (or run-jump-run) simulation.

    Attributes:
        sim: the recorded series (:class:`SimResult`).
        steps: stances as the state machine saw them (touchdown/liftoff times, feet, TOF errors).
        events: (name, time) of touchdowns and liftoffs.
        pit_contacts: number of controller ticks at which a foot touched the pit floor.
        labels: per tick, the state machine's current step label.
        phase: per tick, ``flight`` or ``stance``.
        torso_pitch: per tick, the torso's forward pitch about the world y axis [rad], (N,).
        angular_momentum: per tick, the centroidal angular momentum (world axes, about the
            CoM) [kg m²/s], (N, 3); its y component is the pitch momentum a jump must not
            take into its flight.
        ankle_stop_torque: per tick, |torque| of the right and left ankle-pitch range stops
            [N m], (N, 2) (:func:`ljump.sim.mujoco_sim.joint_stop_torques`).
        qp_recovered: per tick, the rigid QP was infeasible and the recovery QP answered, (N,).
        planned_angular_rate: per tick, the rate of centroidal angular momentum the QP planned
            (``A_g q̈ + Ȧ_g v`` of its ``q̈``, the controller model's) [N m], (N, 3); NaN at a
            tick whose QP failed. Against the change of ``angular_momentum`` it tells a spin the
            controller chose from one the robot took on its own (:func:`stance_angular_impulse`).
    """

    sim: SimResult
    steps: tuple[StepRecord, ...]
    events: tuple[tuple[str, float], ...]
    pit_contacts: int = 0
    labels: tuple[str, ...] = ()
    phase: tuple[str, ...] = ()
    extras: Mapping[str, Any] = field(default_factory=dict)
    torso_pitch: np.ndarray = field(default_factory=lambda: np.zeros(0))
    angular_momentum: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    ankle_stop_torque: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    qp_recovered: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    planned_angular_rate: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def tick_period(self) -> float:
        """The controller tick [s] (the median spacing of the record; 0 for fewer than two)."""
        return float(np.median(np.diff(self.sim.t))) if len(self.sim.t) > 1 else 0.0

    def tick(self, t: float) -> int:
        """Index of the last controller tick not after ``t`` [s]."""
        return min(max(int(np.searchsorted(self.sim.t, t + 1e-9)) - 1, 0), len(self.sim.t) - 1)

    def stance_ticks(self, step: StepRecord) -> slice:
        """The ticks of ``step``'s stance, touchdown to liftoff, both included."""
        return slice(self.tick(step.touchdown_time), self.tick(step.liftoff_time) + 1)

    def airborne_tick(self, t: float) -> int | None:
        """Index of the first tick at or after ``t`` [s] with no foot in contact (a stance
        reference can end while the toe still touches); ``None`` if the record ends first."""
        start = self.tick(t)
        air = ~np.logical_or.reduce([np.asarray(v[start:], bool) for v in self.sim.touching.values()])
        hits = np.flatnonzero(air)
        return start + int(hits[0]) if len(hits) else None


__all__ = ["RunResult"]
