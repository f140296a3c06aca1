"""Configuration: a strict tree of frozen dataclasses loaded from YAML.

``configs/default.yaml`` holds every constant and bound ljump uses, with units in comments.
:func:`load_config` reads it (or another file), applies ``--set key=value`` overrides with
dotted keys (``thrust.max_vertical_grf=3500``) and validates every value. Any unknown key, wrong
type or out-of-range value raises :class:`~ljump.errors.ConfigError` naming the key, the value
and what is allowed, before anything runs.

Validation rules live next to the fields as ``metadata`` (``min``, ``max``, ``choices``,
``unit``) for the sections defined here, and in :data:`EXTERNAL_RULES` for dataclasses owned by
other packages (the template constants, the gait settings), so those stay free of config code.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from ljump.errors import ConfigError
from ljump.gait.settings import GaitSettings
from ljump.templates.params import ModelParams

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG_PATH = REPO_ROOT / "configs" / "default.yaml"

Bounds = tuple[float, float]


def _param(default: Any, unit: str = "", *, min: float | None = None, max: float | None = None,
           choices: tuple[Any, ...] | None = None, doc: str = "") -> Any:
    """A dataclass field with validation metadata (``min``/``max`` inclusive)."""
    meta = {"unit": unit, "min": min, "max": max, "choices": choices, "doc": doc}
    if isinstance(default, (list, dict)):
        raise TypeError("use tuples for defaults")
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class StepBounds:
    """Bounds of the five step parameters x = [theta, phi, l_td, k_s, b_a] (Table III)."""

    theta: Bounds = _param((0.0, math.pi / 4), "rad", min=-math.pi / 2, max=math.pi / 2)
    phi: Bounds = _param((-math.pi / 4, math.pi / 4), "rad", min=-math.pi / 2, max=math.pi / 2)
    l_td: Bounds = _param((0.7, 0.97), "m", min=0.1, max=1.5)
    k_s: Bounds = _param((10e3, 100e3), "N/m", min=1.0, max=1e7)
    b_a: Bounds = _param((-2.0, 2.0), "m/rad", min=-10.0, max=10.0)
    stance_time: Bounds = _param((0.05, 0.6), "s", min=1e-3, max=5.0)


@dataclass(frozen=True)
class FrictionConeTerm:
    """Coulomb friction cone on the total GRF over the stance: ||F_xy|| <= mu F_z."""

    mu: float | None = _param(None, "", min=1e-3, max=10.0,
                              doc="friction coefficient [-]; null switches the term off")
    force: str = _param("spring", choices=("spring", "total"),
                        doc="spring: the leg-spring force f_s r_hat; total: the total GRF, whose "
                            "passive foot-plant impact (m2 stopped from the CoM velocity) "
                            "reaches ||F_xy||/F_z ~ 2.4 at the 6 m/s optimum; with mu = 1.2 on "
                            "it IPOPT finds no solution")


@dataclass(frozen=True)
class HorizontalGrfTerm:
    """Upper bound on the horizontal force over the stance: ||F_xy|| <= limit."""

    limit: float | None = _param(None, "N", min=0.0, max=1e6,
                                 doc="bound on ||F_xy|| [N]; null switches the term off")
    force: str = _param("spring", choices=("spring", "total"),
                        doc="spring: the leg-spring force f_s r_hat; total: the total GRF "
                            "(its passive impact is several kN horizontally at 6 m/s)")


@dataclass(frozen=True)
class BoardTerm:
    """A board for the stance foot: |foot x - x| <= half_width (the takeoff board of a jump)."""

    x: float | None = _param(None, "m", min=-1e3, max=1e3,
                             doc="world x of the board centre [m]; null switches the term off")
    half_width: float = _param(0.0, "m", min=0.0, max=10.0,
                               doc="allowed distance of the foot from x [m]; 0 fixes it")


@dataclass(frozen=True)
class ObstacleTerm:
    """CoM height >= min_com_height while the CoM x is in [x_start, x_end] in the flight after
    liftoff (closed form from the liftoff state; the obstacle must lie after liftoff)."""

    x_start: float | None = _param(None, "m", min=-1e3, max=1e3, doc="world x [m]")
    x_end: float | None = _param(None, "m", min=-1e3, max=1e3, doc="world x [m]")
    min_com_height: float | None = _param(None, "m", min=0.0, max=10.0,
                                          doc="CoM height required over the obstacle [m]")

    def __post_init__(self) -> None:
        given = [v is not None for v in (self.x_start, self.x_end, self.min_com_height)]
        if any(given) and not all(given):
            raise ValueError("x_start, x_end and min_com_height must all be set (or all null)")
        if all(given) and self.x_start > self.x_end:  # type: ignore[operator]
            raise ValueError(f"x_start={self.x_start} exceeds x_end={self.x_end}")


@dataclass(frozen=True)
class StepTermsConfig:
    """Built-in optional terms of a step (:mod:`ljump.jump.builtin_terms`); null = off."""

    friction_cone: FrictionConeTerm = field(default_factory=FrictionConeTerm)
    max_horizontal_grf: HorizontalGrfTerm = field(default_factory=HorizontalGrfTerm)
    board: BoardTerm = field(default_factory=BoardTerm)
    obstacle: ObstacleTerm = field(default_factory=ObstacleTerm)


@dataclass(frozen=True)
class ThrustConfig:
    """Thrust-step problem (paper Section III-A, Table III)."""

    bounds: StepBounds = field(default_factory=StepBounds)
    max_vertical_grf: float = _param(4000.0, "N", min=0.0, max=1e6,
                                     doc="upper bound on the signal chosen by grf_limit")
    grf_limit: str = _param("spring", choices=("spring", "total"),
                            doc="spring: vertical component of the leg-spring force f_s*r_z; "
                                "total: m1(a1z+g)+m2(a2z+g), which contains the passive peak")
    min_com_height: float = _param(0.72, "m", min=0.0, max=2.0)
    max_liftoff_leg_length: float = _param(1.0, "m", min=0.1, max=2.0)
    liftoff_lateral_velocity: float = _param(0.0, "m/s", min=-5.0, max=5.0)
    min_takeoff_angle: float | None = _param(None, "rad", min=-math.pi / 2, max=math.pi / 2,
                                             doc="optional bound on gamma_LO (Fig. 8 study)")
    max_takeoff_angle: float | None = _param(None, "rad", min=-math.pi / 2, max=math.pi / 2)
    objective: str = _param("span", choices=("span", "takeoff_speed"),
                            doc="span: maximize the Fig. 4 span (the paper); takeoff_speed: "
                                "maximize |v_LO| (Fig. 9's frontier, with a fixed angle)")
    terms: StepTermsConfig = field(default_factory=StepTermsConfig)


@dataclass(frozen=True)
class LandingConfig:
    """Landing-step problem (paper Section III-B)."""

    bounds: StepBounds = field(default_factory=StepBounds)
    max_vertical_grf: float = _param(4000.0, "N", min=0.0, max=1e6)
    min_com_height: float = _param(0.72, "m", min=0.0, max=2.0)
    min_touchdown_leg_length: float = _param(0.85, "m", min=0.1, max=2.0)
    max_liftoff_leg_length: float | None = _param(
        None, "m", min=0.1, max=2.0,
        doc="optional; not in the paper's landing step. Without it the 6 m/s landing lifts "
            "off with a ~1.12 m leg; with 1.0 m no exact return to the gait exists (use "
            "return_mode least_squares)")
    position_weight: float = _param(1.0, "1/m^2", min=0.0, max=1e6,
                                    doc="weight of the TOF height error in the objective")
    velocity_weight: float = _param(1.0, "s^2/m^2", min=0.0, max=1e6,
                                    doc="weight of the TOF velocity error in the objective")
    return_mode: str = _param("exact", choices=("exact", "least_squares"),
                              doc="exact: the next TOF equals the gait's (constraints) and the "
                                  "step closest to a gait step is chosen; least_squares: the "
                                  "paper's objective alone (its optimum is not unique)")
    terms: StepTermsConfig = field(default_factory=StepTermsConfig)


@dataclass(frozen=True)
class TranscriptionConfig:
    """How each stance phase becomes NLP variables (DESIGN section 6)."""

    method: str = _param("collocation", choices=("collocation", "multiple_shooting"))
    intervals: int = _param(34, "", min=4, max=1000)
    degree: int = _param(3, "", min=1, max=9, doc="collocation polynomial degree")
    scheme: str = _param("radau", choices=("radau", "legendre"))
    substeps: int = _param(4, "", min=1, max=50, doc="RK4 substeps per shooting interval")
    graded_fraction: float = _param(0.12, "", min=0.0, max=0.9,
                                    doc="fraction of the stance time covered by the fine mesh")
    graded_intervals: int = _param(14, "", min=0, max=500,
                                   doc="intervals in the fine start-of-stance mesh (0: uniform)")


@dataclass(frozen=True)
class SolverConfig:
    """IPOPT options shared by every NLP."""

    tol: float = _param(1e-8, "", min=1e-14, max=1e-2)
    constr_viol_tol: float = _param(1e-8, "", min=1e-14, max=1e-2)
    max_iter: int = _param(500, "", min=1, max=100000)
    print_level: int = _param(0, "", min=0, max=12)
    linear_solver: str = _param("mumps", choices=("mumps", "ma27", "ma57", "spral"))
    mu_strategy: str = _param("monotone", choices=("adaptive", "monotone"))
    mu_init: float = _param(1e-4, "", min=1e-12, max=1e3,
                            doc="initial barrier parameter; the guess is a forward simulation "
                                "close to feasible, so a small monotone barrier converges in "
                                "~15 iterations instead of ~27 (adaptive, mu_init 0.1)")
    codegen: bool = _param(False, doc="compile the per-call derivative Functions with the C "
                                      "compiler, cached on disk (ljump.bench.codegen): ~1.5x "
                                      "faster solves after a one-time ~5 s compile per model, "
                                      "mesh and start state (collocation; RK4 shooting ~5 min)")


@dataclass(frozen=True)
class ConventionsConfig:
    """Choices the paper leaves open; recorded in result.json (DESIGN section 8)."""

    m2_touchdown_velocity: str = _param("com", choices=("com", "leg"))
    leg_twist: str = _param("min_rotation", choices=("min_rotation", "pitch_roll"))


@dataclass(frozen=True)
class Config:
    """The whole configuration tree."""

    model: ModelParams = field(default_factory=ModelParams)
    gait: GaitSettings = field(default_factory=GaitSettings)
    thrust: ThrustConfig = field(default_factory=ThrustConfig)
    landing: LandingConfig = field(default_factory=LandingConfig)
    transcription: TranscriptionConfig = field(default_factory=TranscriptionConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    conventions: ConventionsConfig = field(default_factory=ConventionsConfig)


# Rules for dataclasses defined outside this module: dotted key -> (min, max, unit).
EXTERNAL_RULES: dict[str, tuple[float | None, float | None, str]] = {
    "model.m1": (1e-6, 1e4, "kg"),
    "model.m2": (1e-6, 1e4, "kg"),
    "model.r2": (0.0, 2.0, "m"),
    "model.k2": (0.0, 1e9, "N/m"),
    "model.d2": (0.0, 1e12, "N s/m"),
    "model.c2": (0.0, 10.0, ""),
    "model.g": (0.0, 100.0, "m/s^2"),
    "model.damper_epsilon": (1e-12, 1e-2, "m"),
}


def _field_rules(cls: type, f: dataclasses.Field, key: str) -> dict[str, Any]:
    meta = dict(f.metadata)
    if key in EXTERNAL_RULES:
        lo, hi, unit = EXTERNAL_RULES[key]
        meta.update(min=lo, max=hi, unit=unit)
    return meta


def _allowed_text(meta: Mapping[str, Any], type_name: str) -> str:
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if meta.get("choices"):
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta.get("min"), meta.get("max")
    if lo is not None and hi is not None:
        return f"a {type_name} in [{lo:g}, {hi:g}]{unit}"
    if lo is not None:
        return f"a {type_name} >= {lo:g}{unit}"
    if hi is not None:
        return f"a {type_name} <= {hi:g}{unit}"
    return f"a {type_name}{unit}"


def _coerce_scalar(value: Any, target: type, key: str, meta: Mapping[str, Any]) -> Any:
    type_name = {float: "number", int: "integer", str: "string", bool: "boolean"}[target]

    def fail() -> ConfigError:
        return ConfigError(f"{key}={value!r} is not allowed: expected {_allowed_text(meta, type_name)}")

    if target is bool:
        if not isinstance(value, bool):
            raise fail()
        return value
    if target is str:
        if not isinstance(value, str):
            raise fail()
        out: Any = value
    elif target is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise fail()
        out = int(value)
    else:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise fail()
        out = float(value)
        if not math.isfinite(out):
            raise fail()
    choices = meta.get("choices")
    if choices and out not in choices:
        raise fail()
    lo, hi = meta.get("min"), meta.get("max")
    if target in (int, float) and ((lo is not None and out < lo) or (hi is not None and out > hi)):
        raise fail()
    return out


def _coerce(value: Any, annotation: Any, key: str, meta: Mapping[str, Any]) -> Any:
    """Check ``value`` against a field's type annotation and rules; return the typed value."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        non_none = [a for a in args if a is not type(None)]
        if value is None and type(None) in args:
            return None
        return _coerce(value, non_none[0], key, meta)
    if origin is tuple:
        items = args
        if not isinstance(value, (list, tuple)) or len(value) != len(items):
            raise ConfigError(
                f"{key}={value!r} is not allowed: expected a list of {len(items)} "
                f"{_allowed_text(meta, 'number')[2:]}")
        out = tuple(_coerce_scalar(v, t, key, meta) for v, t in zip(value, items))
        if len(out) == 2 and all(isinstance(v, float) for v in out) and out[0] > out[1]:
            raise ConfigError(f"{key}={list(value)!r} is not allowed: lower bound exceeds upper bound")
        return out
    if annotation in (float, int, str, bool):
        return _coerce_scalar(value, annotation, key, meta)
    raise TypeError(f"unsupported config annotation {annotation!r} at {key}")


def _build(cls: type, data: Mapping[str, Any], prefix: str) -> Any:
    """Build dataclass ``cls`` from defaults updated by the mapping ``data`` (strict)."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{prefix or 'config'}={data!r} is not allowed: expected a mapping of keys")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        key = f"{prefix}.{unknown[0]}" if prefix else str(unknown[0])
        raise ConfigError(f"unknown key {key!r}: allowed keys at {prefix or 'top level'} are "
                          + ", ".join(sorted(fields)))
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        key = f"{prefix}.{name}" if prefix else name
        annotation = hints[name]
        if dataclasses.is_dataclass(annotation):
            kwargs[name] = _build(annotation, data.get(name, {}) or {}, key)
        elif name in data:
            kwargs[name] = _coerce(data[name], annotation, key, _field_rules(cls, f, key))
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as exc:  # a dataclass's own __post_init__ check
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"{prefix or 'config'}: {exc}") from None


def _set_dotted(tree: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = tree
    for part in parts[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ConfigError(f"unknown key {key!r}: {part!r} is not a section")
        node = child
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``"a.b=value"`` into the dotted key and a YAML-parsed value."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"--set {text!r} is not allowed: expected KEY=VALUE with a dotted key, "
                          "e.g. thrust.max_vertical_grf=3500")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        value = raw
    return key, value


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping; a missing or malformed file is a ConfigError."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ConfigError(f"config={str(p)!r} cannot be read: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = f" (line {line + 1})" if line is not None else ""
        raise ConfigError(f"config={str(p)!r} is not valid YAML{where}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"config={str(p)!r} is not allowed: expected a YAML mapping at top level")
    return data


def config_from_dict(data: Mapping[str, Any]) -> Config:
    """Build and validate a :class:`Config` from a nested mapping (missing keys keep defaults)."""
    return _build(Config, data, "")


def load_config(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = (),
                extra: Mapping[str, Any] | None = None) -> Config:
    """Load ``path`` (default ``configs/default.yaml``), then ``extra`` and ``overrides`` on top.

    ``overrides`` are ``"dotted.key=value"`` strings (values parsed as YAML scalars/lists);
    ``extra`` maps dotted keys to values (used by sweeps).
    """
    base = DEFAULT_CONFIG_PATH if path is None else Path(path)
    data = read_yaml(base) if base.exists() or path is not None else {}
    given = list((extra or {}).items()) + [parse_override(text) for text in overrides]
    for key, value in given:
        _set_dotted(data, key, value)
    return with_explicit_keys(config_from_dict(data), (key for key, _ in given))


def with_explicit_keys(config: Config, keys: Iterable[str]) -> Config:
    """``config`` with ``keys`` (dotted) recorded as set by the caller (:func:`explicit_keys`).

    The record is not a field: it stays out of ``to_dict`` and result.json, and a config
    rebuilt from a dict has none. It exists for layers that put their own defaults on top of a
    config, such as the humanoid's (``ljump.sim.plans.humanoid_config``). Those layers cannot
    tell a key set to its default value from an untouched one by comparing values."""
    object.__setattr__(config, "_explicit_keys", explicit_keys(config) | frozenset(keys))
    return config


def explicit_keys(config: Config) -> frozenset[str]:
    """The dotted keys a caller set on ``config``: :func:`load_config`'s ``overrides`` (``--set``)
    and ``extra``, and :func:`ljump.api.update_config`'s ``values``, at any value (a YAML file's
    keys are not counted: a copy of the defaults would count them all)."""
    return frozenset(getattr(config, "_explicit_keys", frozenset()))


def to_dict(config: Any) -> dict[str, Any]:
    """The config as plain nested dicts/lists (for result.json and sweeps)."""
    out = dataclasses.asdict(config)

    def listify(node: Any) -> Any:
        if isinstance(node, dict):
            return {k: listify(v) for k, v in node.items()}
        if isinstance(node, tuple):
            return [listify(v) for v in node]
        return node

    return listify(out)


def known_keys(cls: type = Config, prefix: str = "") -> list[str]:
    """Every dotted leaf key of the config tree (for error messages and sweep validation)."""
    keys: list[str] = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key = f"{prefix}.{f.name}" if prefix else f.name
        if dataclasses.is_dataclass(hints[f.name]):
            keys.extend(known_keys(hints[f.name], key))
        else:
            keys.append(key)
    return keys
