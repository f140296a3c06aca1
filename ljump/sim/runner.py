"""One call to run a named scenario end to end: models, controller, simulation, optional video."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ljump.sim.mujoco_sim import Push, SimResult, simulate
from ljump.sim.scenarios import Bounce, Squat, Stand, make_scenario


def finish_simulate(
    lines: list[str],
    out: str | Path | None,
    save_figures: Callable[[Path], list[Path]],
    doc: dict[str, Any],
    fall_time: float | None,
) -> int:
    """The common end of ``ljump simulate``: figures, then ``sim.json`` last (its presence means
    the run finished), the summary on stdout and the exit status (1 and one ``error:`` line if
    the robot fell at ``fall_time`` [s], else 0)."""
    from ljump.io import write_json

    if out is not None:
        out = Path(out)
        figures = save_figures(out)
        write_json(out / "sim.json", doc)
        lines.append(f"  wrote {out / 'sim.json'} and {', '.join(p.name for p in figures)}")
    sys.stdout.write("\n".join(lines) + "\n")
    if fall_time is not None:
        sys.stderr.write(f"error: the robot fell at t = {fall_time:.3f} s\n")
        return 1
    return 0


def run_scenario(
    name: str,
    *,
    duration: float | None = None,
    video: str | Path | None = None,
    pushes: tuple[Push, ...] = (),
    fps: float = 30.0,
) -> tuple[SimResult, Stand | Squat | Bounce]:
    """Simulate scenario ``name`` (see :data:`ljump.sim.scenarios.SCENARIOS`).

    Args:
        name: ``stand``, ``squat`` or ``bounce``.
        duration: simulated time [s] (default: the scenario's).
        video: write an MP4 of the run here (offscreen rendering).
        pushes: optional test disturbances.
        fps: video frame rate [frames per simulated second].

    Returns:
        The result and the scenario object (which holds e.g. the standing CoM height).
    """
    if video is not None:
        from ljump.sim import render  # sets MUJOCO_GL before MuJoCo is imported below  # noqa: F401
    from ljump.control.controller import WholeBodyController
    from ljump.control.robot import load_pinocchio
    from ljump.sim.bridge import controller_robot
    from ljump.sim.model import load_mujoco

    scenario = make_scenario(name, duration)
    mj_model, mj_data = load_mujoco()
    pin_model, _ = load_pinocchio()
    controller = WholeBodyController(controller_robot(mj_model, pin_model, scenario.initial_qpos(mj_model)))
    if video is None:
        return simulate(mj_model, mj_data, controller, scenario, duration=duration, pushes=pushes), scenario
    from ljump.sim.render import VideoRecorder

    with VideoRecorder(mj_model, video, fps=fps) as recorder:
        result = simulate(
            mj_model, mj_data, controller, scenario, duration=duration, pushes=pushes, on_step=recorder
        )
    return result, scenario
