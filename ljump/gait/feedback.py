"""Step-to-step foot-placement feedback from the exact apex return-map Jacobian.

Linearized about a gait's TOF x* = [z, vx, vy] and controls u*, one step maps a TOF error
e = x - x* to the mirrored next-TOF error e' = A e + B du, with A = M dF/dx, B = M dF/du and
M = diag(1, 1, -1) (the next step is the mirror image). The 3D-SLIP conserves energy and the
leg placement (theta, phi) cannot change it, so only two directions are controllable; the
dead-beat law puts the next TOF height and lateral velocity back on the gait in one step, and
the forward speed follows from energy.
"""

from __future__ import annotations

import numpy as np

from ljump.gait.running import Gait
from ljump.gait.settings import GaitSettings
from ljump.gait.step_map import return_map_jacobian
from ljump.templates.params import ModelParams

MIRROR = np.diag([1.0, 1.0, -1.0])


def foot_placement_gain(gait: Gait, settings: GaitSettings | None = None,
                        params: ModelParams | None = None) -> np.ndarray:
    """Dead-beat gain K (2x3): [dtheta, dphi] = K [dz, dvx, dvy] at the TOF of ``gait``.

    Units: rows rad, columns per m (z) and per m/s (vx, vy). With these corrections the
    linearized next TOF has the gait's height and (mirrored) lateral velocity. For the other
    leg's step use ``diag(1, -1) @ K @ diag(1, 1, -1)`` (phi and vy flip sign).
    """
    jac = return_map_jacobian(gait.return_map(settings, params))(tof=gait.tof_state,
                                                                 u=gait.controls)
    a = MIRROR @ np.asarray(jac["d_tof"], dtype=float)
    b = MIRROR @ np.asarray(jac["d_u"], dtype=float)[:, 0:2]
    rows = [0, 2]  # height and lateral velocity; forward speed is fixed by energy
    return -np.linalg.solve(b[rows, :], a[rows, :])
