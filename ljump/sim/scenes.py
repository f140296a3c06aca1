"""Runway scenes around ``models/humanoid.xml``: a flat runway, or a runway with a pit (gap).

The robot description stays the one MJCF; a scene is built by loading it as a ``mujoco.MjSpec``
and replacing its infinite ``floor`` plane by ground boxes:

- ``runway(gap=None)``: one long box whose top face is z = 0 (same surface as the plane: same
  friction and contact parameters, copied from the model's floor geom);
- ``runway(gap=(x_start, width))``: two boxes with a hole ``x_start <= x <= x_start + width``
  between them and a pit floor ``pit_depth`` below the runway. The pit floor is a contact
  surface too (so a foot in the pit really lands there), but it is named ``pit`` so a run can
  tell "touched the pit" from "stood on the runway" (:func:`pit_geom_ids`).

Ground geoms keep ``contype=1`` so the foot spheres (``contype=0, conaffinity=1``) collide with
them, and nothing else does (models/humanoid.xml explains the filter).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ljump.errors import ConfigError
from ljump.sim.model import model_path

RUNWAY_BACK = -20.0  # [m] where the runway starts (x), behind the robot's start
RUNWAY_LENGTH = 200.0  # [m] total runway length: enough for any run at <= 10 m/s for 15 s
RUNWAY_HALF_WIDTH = 3.0  # [m]
RUNWAY_THICKNESS = 0.5  # [m] box depth below z = 0
PIT_DEPTH = 1.0  # [m] pit floor below the runway surface: a foot in the pit cannot reach z = 0
GROUND_GEOM_PREFIX = "runway"
PIT_GEOM = "pit"


@dataclass(frozen=True)
class Gap:
    """A pit across the runway.

    Attributes:
        start: x of the near (take-off side) edge [m].
        width: length of the hole along x [m] (> 0).
        depth: pit floor below the runway surface [m].
    """

    start: float
    width: float
    depth: float = PIT_DEPTH

    def __post_init__(self) -> None:
        if not (np.isfinite(self.width) and self.width > 0.0):
            raise ConfigError(f"gap width={self.width!r} is not allowed: expected a number > 0 m")
        if not (np.isfinite(self.depth) and self.depth > 0.0):
            raise ConfigError(f"gap depth={self.depth!r} is not allowed: expected a number > 0 m")
        if not np.isfinite(self.start):
            raise ConfigError(f"gap start={self.start!r} is not allowed: expected a finite x [m]")

    @property
    def end(self) -> float:
        """x of the far (landing side) edge [m]."""
        return self.start + self.width

    def contains(self, x: float) -> bool:
        """Whether ``x`` [m] lies over the hole."""
        return self.start < x < self.end


def _box(spec: mujoco.MjSpec, template: mujoco._specs.MjsGeom, name: str, x0: float, x1: float, top: float) -> None:
    """Add a ground box spanning ``x0..x1`` with its top face at z = ``top``."""
    g = spec.worldbody.add_geom()
    g.name = name
    g.type = mujoco.mjtGeom.mjGEOM_BOX
    g.size = [0.5 * (x1 - x0), RUNWAY_HALF_WIDTH, 0.5 * RUNWAY_THICKNESS]
    g.pos = [0.5 * (x0 + x1), 0.0, top - 0.5 * RUNWAY_THICKNESS]
    # Same surface as the original plane: contact filter, friction, solver parameters. Not
    # solmix: MuJoCo 4.2 dropped it, and the floor's solref/solimp equal the feet's (CONTACT in
    # models/build_humanoid.py), so no mixing weight changes the pair's.
    for attr in ("contype", "conaffinity", "condim", "friction", "solref", "solimp", "margin", "priority"):
        setattr(g, attr, getattr(template, attr))
    g.material = template.material
    g.rgba = template.rgba


def runway_spec(gap: Gap | None = None, path: str | Path | None = None) -> mujoco.MjSpec:
    """The humanoid MJCF with its floor replaced by a runway (optionally with a pit)."""
    spec = mujoco.MjSpec.from_file(str(path if path is not None else model_path()))
    floors = [g for g in spec.worldbody.geoms if g.name == "floor"]
    if len(floors) != 1:
        raise ConfigError("the humanoid model must have exactly one world geom named 'floor'")
    floor = floors[0]
    x_back, x_front = RUNWAY_BACK, RUNWAY_BACK + RUNWAY_LENGTH
    if gap is None:
        _box(spec, floor, f"{GROUND_GEOM_PREFIX}_0", x_back, x_front, 0.0)
    else:
        if not x_back + 1.0 < gap.start < gap.end < x_front - 1.0:
            raise ConfigError(f"gap {gap.start:g}..{gap.end:g} m must lie on the runway ({x_back:g}..{x_front:g} m)")
        _box(spec, floor, f"{GROUND_GEOM_PREFIX}_0", x_back, gap.start, 0.0)
        _box(spec, floor, f"{GROUND_GEOM_PREFIX}_1", gap.end, x_front, 0.0)
        _box(spec, floor, PIT_GEOM, gap.start, gap.end, -gap.depth)
    spec.delete(floor)
    return spec


def load_runway(gap: Gap | None = None, path: str | Path | None = None) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Compile :func:`runway_spec` and make a fresh data (zero pose, forward kinematics done)."""
    model = runway_spec(gap, path).compile()
    # The 200 m runway would set the model's extent (which scales the renderer's clip planes
    # and default camera) to 200 m, hiding a 1.7 m robot at 3 m; keep the robot's scale.
    reference, _ = _robot_statistics(path)
    model.stat.extent = reference
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _robot_statistics(path: str | Path | None) -> tuple[float, np.ndarray]:
    """(extent, centre) of the robot model alone, as MuJoCo computes them."""
    model = mujoco.MjModel.from_xml_path(str(path if path is not None else model_path()))
    return float(model.stat.extent), np.array(model.stat.center)


def pit_geom_ids(model: mujoco.MjModel) -> frozenset[int]:
    """Ids of the pit floor geoms (empty for a flat runway)."""
    return frozenset(i for i in range(model.ngeom) if model.geom(i).name == PIT_GEOM)


def ground_geom_ids(model: mujoco.MjModel) -> frozenset[int]:
    """Ids of the runway surface geoms (not the pit)."""
    return frozenset(i for i in range(model.ngeom) if model.geom(i).name.startswith(GROUND_GEOM_PREFIX))
