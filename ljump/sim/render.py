"""Offscreen MP4 recording of a simulation with ``mujoco.Renderer`` and ``imageio-ffmpeg``.

Rendering is headless: ``MUJOCO_GL=egl`` is set here unless the user chose a backend, and it
must be set before MuJoCo is first imported (MuJoCo picks its GL backend at import), so import
this module — or set the variable — before anything else imports ``mujoco``.

:class:`VideoRecorder` is an ``on_step`` hook for :func:`ljump.sim.mujoco_sim.simulate`: it grabs
a frame whenever simulated time passes the next frame time (``fps`` frames per simulated second,
so the video plays in real time whatever the simulation speed) from the model's tracking camera.
The MP4 is written to a temporary name and renamed on :meth:`VideoRecorder.close`.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path  # noqa: E402
from types import TracebackType  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from ljump.errors import SimulationError  # noqa: E402

DEFAULT_CAMERA = "track"  # the model's side camera that follows the CoM (models/humanoid.xml)


def tracking_camera(
    model: mujoco.MjModel, body: str = "pelvis", *, distance: float = 2.8, azimuth: float = 90.0, elevation: float = -4.0
) -> mujoco.MjvCamera:
    """A free camera that follows ``body`` from the robot's left side (azimuth 90 deg)."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = int(model.body(body).id)
    cam.distance = distance
    cam.azimuth = azimuth
    cam.elevation = elevation
    return cam


class VideoRecorder:
    """Record frames of a running simulation into an MP4 (H.264).

    Args:
        model: the compiled MuJoCo model.
        path: output ``.mp4``.
        fps: frames per simulated second.
        width, height: frame size [px] (multiples of 16 keep the encoder from resizing).
        camera: a camera name in the model, or an ``MjvCamera``; default: :func:`tracking_camera`
            (closer than the model's own ``track`` camera).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: str | Path,
        *,
        fps: float = 30.0,
        width: int = 640,
        height: int = 480,
        camera: str | mujoco.MjvCamera | None = None,
    ) -> None:
        import imageio_ffmpeg

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.stem}.tmp{self.path.suffix or '.mp4'}")
        self.fps = float(fps)
        self._period = 1.0 / self.fps
        self._next = 0.0
        self.frames = 0
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # the GL backend is missing or broken
            raise SimulationError(f"cannot create an offscreen renderer (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): {exc}") from exc
        self._camera = tracking_camera(model) if camera is None else camera
        self._writer = imageio_ffmpeg.write_frames(
            str(self._tmp), (width, height), fps=self.fps, codec="libx264", pix_fmt_out="yuv420p", quality=7
        )
        self._writer.send(None)  # start the generator
        self._closed = False

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """``on_step`` hook: add a frame if simulated time reached the next frame time."""
        if data.time + 1e-12 < self._next:
            return
        self._next += self._period
        self.capture(data)

    def capture(self, data: mujoco.MjData) -> np.ndarray:
        """Render the current state and append it to the video; returns the RGB frame."""
        self._renderer.update_scene(data, camera=self._camera)
        frame = self._renderer.render()
        self._writer.send(np.ascontiguousarray(frame))
        self.frames += 1
        return frame

    def close(self) -> Path:
        """Finish the file and move it into place; returns its path."""
        if not self._closed:
            self._closed = True
            self._writer.close()
            self._renderer.close()
            os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Stop without producing the file (e.g. after an error)."""
        if not self._closed:
            self._closed = True
            try:
                self._writer.close()
            finally:
                self._renderer.close()
                if self._tmp.exists():
                    self._tmp.unlink()

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
