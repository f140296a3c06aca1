"""Name -> stance model lookup, so callers can switch template models by a config string."""

from __future__ import annotations

from types import ModuleType

import casadi as ca

from ljump.errors import ConfigError
from ljump.templates import leg_extension, long_jump, slip3d
from ljump.templates.params import ModelParams

MODELS: tuple[str, ...] = ("slip3d", "leg_extension", "long_jump")

_MODULES: dict[str, ModuleType] = {
    "slip3d": slip3d, "leg_extension": leg_extension, "long_jump": long_jump,
}


def _module(model: str) -> ModuleType:
    if model not in _MODULES:
        raise ConfigError(f"model = {model!r}: allowed {', '.join(MODELS)}")
    return _MODULES[model]


def stance_function(model: str, params: ModelParams) -> ca.Function:
    """The stance ca.Function of ``model`` ('slip3d' | 'leg_extension' | 'long_jump')."""
    makers = {"slip3d": slip3d.slip3d_stance,
              "leg_extension": leg_extension.leg_extension_stance,
              "long_jump": long_jump.long_jump_stance}
    _module(model)
    return makers[model](params)


def state_names(model: str) -> tuple[str, ...]:
    """State names of ``model`` (plot labels)."""
    return tuple(_module(model).STATE_NAMES)


def state_units(model: str) -> tuple[str, ...]:
    """State units of ``model``."""
    return tuple(_module(model).STATE_UNITS)


def param_names(model: str) -> tuple[str, ...]:
    """Names of the stance Function's p entries of ``model``."""
    return tuple(_module(model).PARAM_NAMES)


def param_units(model: str) -> tuple[str, ...]:
    """Units of the stance Function's p entries of ``model``."""
    return tuple(_module(model).PARAM_UNITS)
