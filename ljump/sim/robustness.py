"""Robustness checks of issue 8: the run (or run-jump-run) with the controller's model, the
start or the body perturbed; each returns the run's ``sim.json`` document plus ``case``.

The perturbations act only where a real robot would meet them: link masses and inertias wrong
in the controller's Pinocchio model (the simulated robot keeps its own), a push on the pelvis
through MuJoCo's ``xfrc_applied``, a release off the gait's speed, and an approach speed error
(the speed the run aims at held off the gait's, as a biased speed estimate would).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ljump.control.robot import load_pinocchio
from ljump.control.running import GaitSpec, RunnerSettings
from ljump.errors import ConfigError
from ljump.sim.jump import RUNUP_EARLY, STEPS_BEFORE, release_off_speed, run_simulation, run_summary, running_gains, simulate_jump
from ljump.sim.plans import JumpSetup, running_gait
from ljump.sim.scenes import load_runway

def scaled_mass_model(model: pin.Model, factor: float) -> pin.Model:
    """A copy of ``model`` with every link's mass and rotational inertia scaled by ``factor``
    (CoM positions kept): the controller's model error of a robustness check."""
    out = model.copy()
    for i in range(1, out.njoints):
        inertia = out.inertias[i]
        out.inertias[i] = pin.Inertia(inertia.mass * factor, inertia.lever.copy(), inertia.inertia * factor)
    return out


def jittered_release(gait: GaitSpec, seed: int, jitter: float, offset: float = 0.0) -> np.ndarray:
    """A batch run's release velocity [m/s]: the gait's TOF velocity plus N(0, ``jitter``) [m/s]
    in x and y from ``numpy.random.default_rng(seed)`` (so a batch repeats), plus ``offset``
    [m/s] in x (examples/05 and 07)."""
    rng = np.random.default_rng(seed)
    return gait.tof_velocity(gait.leg) + np.r_[rng.normal(0.0, jitter, 2), 0.0] + np.r_[offset, 0.0, 0.0]


ROBUSTNESS_CASES: dict[str, dict[str, Any]] = {
    "nominal": {},
    "mass_plus_5pct": {"mass_factor": 1.05},
    "mass_minus_5pct": {"mass_factor": 0.95},
    "lateral_impulse_30Ns": {"lateral_impulse": (1.0, 30.0, 0.1)},
    "release_plus_0.3": {"speed_error": 0.3},
    "release_minus_0.3": {"speed_error": -0.3},
    "approach_plus_0.3": {"speed_error": 0.3, "approach_speed_error": 0.3},
    "approach_minus_0.3": {"speed_error": -0.3, "approach_speed_error": -0.3},
}
"""Robustness checks of issue #8: controller model mass error, a lateral push during the
approach (30 N s over 0.1 s on the pelvis at t = 1 s), a release speed error (``release_*``:
released off the gait's speed, the run aims back at it within two stances) and an approach
speed error (``approach_*``: released so and held there until the landing,
:attr:`~ljump.control.running.RunnerSettings.approach_speed_error`)."""


def robustness_check(
    case: str, *, duration: float = 4.0, speed: float = 6.0, jump: JumpSetup | None = None, gap: float | None = None,
    toe_off: bool = False, model_file: str | Path | None = None, settings: RunnerSettings | None = None,
    board_shift: float = 0.0, com_offset: float | None = None, runup_early: int = RUNUP_EARLY,
    steps_before: int = STEPS_BEFORE,
) -> dict[str, Any]:
    """Steady running (or, with ``jump``, the run-jump-run, over a pit ``gap`` m wide if given)
    under one of :data:`ROBUSTNESS_CASES`; returns the sim.json document plus ``case``.
    ``toe_off``, ``model_file`` (a humanoid variant), ``settings`` (the state machine's),
    ``board_shift``, ``runup_early`` and ``steps_before`` (the jump only) as in :func:`~ljump.sim.jump.simulate_jump`;
    ``com_offset``: the steady run's CoM above the template point [m] (default
    :func:`~ljump.sim.plans.steady_com_offset`; a jump runs at its ``jump.gait``'s)."""
    if case not in ROBUSTNESS_CASES:
        raise ConfigError(f"case={case!r} is not allowed: expected one of {sorted(ROBUSTNESS_CASES)}")
    spec = ROBUSTNESS_CASES[case]
    gait = running_gait(speed, com_offset=com_offset, toe_off=toe_off) if jump is None else jump.gait
    pin_model, _ = load_pinocchio(model_file)
    ctrl_model = scaled_mass_model(pin_model, spec["mass_factor"]) if "mass_factor" in spec else None
    v0 = release_off_speed(gait, spec.get("speed_error", 0.0))
    if "approach_speed_error" in spec:
        settings = replace(settings or RunnerSettings(), approach_speed_error=spec["approach_speed_error"])
    kwargs = {"controller_model": ctrl_model, "release_velocity": v0, "lateral_impulse": spec.get("lateral_impulse"),
              "settings": settings}
    if jump is not None:
        _, doc = simulate_jump(speed, gap=gap, setup=jump, toe_off=toe_off, model_file=model_file,
                               board_shift=board_shift, runup_early=runup_early, steps_before=steps_before, **kwargs)
    else:
        mj_model, mj_data = load_runway(None, model_file)
        result = run_simulation(gait, duration=duration, models=(mj_model, mj_data, pin_model),
                                gains=running_gains(toe_off), **kwargs)
        doc = run_summary(result)
    doc["case"] = case
    return doc
