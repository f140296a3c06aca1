"""Fixed constants of the Long Jump 3D-SLIP model (Table I of the paper)."""

from __future__ import annotations

from dataclasses import dataclass

from ljump.errors import ConfigError


@dataclass(frozen=True)
class ModelParams:
    """Table I constants plus gravity and the damper smoothing length.

    Use :func:`dataclasses.replace` for variations (e.g. a tiny ``m2`` in tests).
    """

    m1: float = 58.1  # main mass carried by the SLIP spring [kg]
    m2: float = 14.5  # stance-leg (foot-plant) mass [kg]
    r2: float = 0.25  # radius of m2's rest point on the leg, measured from the foot [m]
    k2: float = 14.6e3  # stiffness coefficient of m2's nonlinear spring-damper [N/m per m^c2]
    d2: float = 10**8.5  # damping coefficient of m2's nonlinear spring-damper [N s/m per m^c2]
    c2: float = 2.8  # exponent of the nonlinear spring-damper |p'_2|^c2 [-]
    g: float = 9.81  # gravity magnitude, acting along -z [m/s^2]
    # Smoothing length of |p'|^c2 (see long_jump._smooth_abs_pow): the exact form has a NaN
    # Hessian at p' = 0, the touchdown state. 1e-6 m is ~1e-4 of the ~1 cm deflections of m2
    # in stance; tests show GRF peak and liftoff state change < 1e-3 relative vs 1e-7 m.
    damper_epsilon: float = 1e-6  # [m]

    def __post_init__(self) -> None:
        for name in ("m1", "m2", "g", "damper_epsilon"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"model.{name} = {getattr(self, name)!r}: must be > 0")
        for name in ("r2", "k2", "d2", "c2"):
            if getattr(self, name) < 0.0:
                raise ConfigError(f"model.{name} = {getattr(self, name)!r}: must be >= 0")

    @property
    def m(self) -> float:
        """Total mass m1 + m2 [kg] (the 3D-SLIP point mass)."""
        return self.m1 + self.m2

    def gravity(self) -> tuple[float, float, float]:
        """Gravity vector [m/s^2] in inertial coordinates (z up)."""
        return (0.0, 0.0, -self.g)
