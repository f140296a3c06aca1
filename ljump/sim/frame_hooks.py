"""Per-physics-step hooks that show a run while it is simulated: the MP4 recorder
(:class:`ljump.sim.render.VideoRecorder`, imported only when a video is asked for, so that
MuJoCo's GL backend is chosen by whoever imports MuJoCo first) and MuJoCo's passive viewer.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import mujoco

from ljump.errors import SimulationError


class PassiveViewer:
    """``on_step`` hook that mirrors the simulation in MuJoCo's passive viewer, in real time."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        import mujoco.viewer

        try:
            self._handle = mujoco.viewer.launch_passive(model, data)
        except Exception as exc:  # no display / GL
            raise SimulationError(f"cannot open the interactive viewer: {exc}") from exc
        self._wall0 = time.perf_counter()

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if not self._handle.is_running():
            return
        lag = data.time - (time.perf_counter() - self._wall0)
        if lag > 0:
            time.sleep(lag)
        self._handle.sync()

    def close(self) -> None:
        self._handle.close()


@contextmanager
def frame_hooks(mj_model: mujoco.MjModel, mj_data: mujoco.MjData, video: Any, viewer: bool,
                 fps: float) -> Iterator[Callable[[mujoco.MjModel, mujoco.MjData], None] | None]:
    """The per-step hook that feeds the video recorder and/or the viewer (None if neither);
    recorders are closed on success and aborted on any error."""
    hooks: list[Any] = []
    if video is not None:
        from ljump.sim.render import VideoRecorder

        hooks.append(VideoRecorder(mj_model, video, fps=fps))
    if viewer:
        hooks.append(PassiveViewer(mj_model, mj_data))

    def on_step(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        for h in hooks:
            h(m, d)

    try:
        yield on_step if hooks else None
    except BaseException:
        for h in hooks:
            getattr(h, "abort", getattr(h, "close", lambda: None))()
        raise
    for h in hooks:
        h.close()


__all__ = ["PassiveViewer", "frame_hooks"]
