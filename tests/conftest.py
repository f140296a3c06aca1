"""Shared pytest set-up."""

from __future__ import annotations

import os

# Offscreen rendering on CPU for every test that touches MuJoCo's renderer.
os.environ.setdefault("MUJOCO_GL", "egl")


import pytest  # noqa: E402

from ljump.control.proxqp_backend import load_proxqp  # noqa: E402

# ProxSuite's portable build before any test module's `importorskip("proxsuite")` loads a
# vectorised one: the tests then run the solver the package runs.
load_proxqp()


@pytest.fixture(scope="session")
def humanoid_robot():
    """The controller's view of ``models/humanoid.xml`` and its nominal MuJoCo ``qpos``."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("mujoco")
    from ljump.control.robot import load_pinocchio
    from ljump.sim.bridge import controller_robot
    from ljump.sim.model import load_mujoco
    from ljump.sim.scenarios import nominal_qpos

    mj_model, _ = load_mujoco()
    pin_model, _ = load_pinocchio()
    qpos = nominal_qpos(mj_model)
    return controller_robot(mj_model, pin_model, qpos), qpos


@pytest.fixture(scope="session")
def humanoid_builder():
    """``models/build_humanoid.py`` as a module (a script, not part of the package): its
    ``build()`` and its ``main(argv)``, which writes variants with ``--out``."""
    import importlib.util
    import sys
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "build_humanoid", Path(__file__).resolve().parents[1] / "models" / "build_humanoid.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while being created
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[spec.name]
    return module
