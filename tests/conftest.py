"""Shared pytest set-up."""

from __future__ import annotations

import os

# Offscreen rendering on CPU for every test that touches MuJoCo's renderer.
os.environ.setdefault("MUJOCO_GL", "egl")
