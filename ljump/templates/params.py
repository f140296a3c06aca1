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
    k2: float = 14.6e3  # m2 spring, force k2 p |p|^c2 [N/m^(1+c2)] (paper: "kN/m")
    d2: float = 10**8.5  # m2 damper, force d2 p' |p|^c2 [N s/m^(1+c2)]
    c2: float = 2.8  # exponent of the nonlinear spring-damper |p'_2|^c2 [-]
    g: float = 9.81  # gravity magnitude, acting along -z [m/s^2]
    # Smoothing length of |p'|^c2 (see long_jump.smooth_abs_pow): the exact form has a NaN
    # Hessian at p' = 0, the touchdown state. m2's deflections in stance are ~1 cm, so 1e-5 m
    # changes the GRF peak and liftoff state by < 1e-6 relative (tested against 1e-6 m)
    # while keeping the third derivatives near p' = 0 moderate for Newton-type solvers.
    damper_epsilon: float = 1e-5  # [m]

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
