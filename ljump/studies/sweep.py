"""Sweep files: a base config, fixed overrides and grid/zipped values, expanded into cases.

A sweep file is YAML::

    name: fig8_takeoff_angle          # optional label
    base: default                     # 'default' (configs/default.yaml) or a path relative
                                      # to the sweep file
    set:                              # fixed overrides for every case (dotted keys)
      transcription.intervals: 30
    sweep:                            # one block, or a list of blocks whose cases are
      mode: grid                      # concatenated; grid = Cartesian product (first key
      values:                         # varies slowest), zip = element-wise (equal lengths)
        speed: [6.0]
        takeoff_angle_deg: [8, 12, 16]
    stages: full                      # full: gait, thrust, landing | thrust: gait and thrust
    timeout: 300                      # per-case wall-clock limit [s] (null: none)
    chain: 1                          # cases per warm-start chain (1: every case cold)
    plot: fig8                        # figure(s) written after the cases (see figures.py)

Sweepable keys are every dotted config key (:func:`ljump.config.known_keys`) and these
derived keys:

- ``speed`` [m/s]: the approach speed (required, in ``set:`` or in a block);
- ``takeoff_angle_deg`` [deg]: fixes the takeoff-velocity angle gamma_LO by setting both
  ``thrust.min_takeoff_angle`` and ``thrust.max_takeoff_angle`` to its value in radians;
  ``null`` leaves gamma_LO free (the unconstrained optimum).

Every case's config is built and validated by :func:`validate_cases` before any case runs, so a
bad key or value is a :class:`~ljump.errors.ConfigError` naming it.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from ljump.config import Config, DEFAULT_CONFIG_PATH, known_keys, load_config, read_yaml
from ljump.errors import ConfigError

#: keys a sweep file may have at top level.
TOP_LEVEL_KEYS = ("name", "description", "base", "set", "sweep", "stages", "timeout", "chain",
                  "plot")
BLOCK_KEYS = ("mode", "values")
MODES = ("grid", "zip")
STAGES = ("full", "thrust")
#: keys that are not config keys: the approach speed and the derived takeoff-angle key.
DERIVED_KEYS = ("speed", "takeoff_angle_deg")
MAX_SPEED = 12.0  # [m/s], the same limit as ``ljump optimize --speed``


@dataclass(frozen=True)
class SweepBlock:
    """One ``sweep:`` block: ``mode`` (grid | zip) and ``values`` {key: [values...]}."""

    mode: str
    values: dict[str, tuple[Any, ...]]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file (see the module docstring for the meaning of each field)."""

    name: str
    base: Path | None            # None: configs/default.yaml
    fixed: dict[str, Any]        # ``set:`` (dotted or derived keys)
    blocks: tuple[SweepBlock, ...]
    stages: str = "full"
    timeout: float | None = None  # [s] per case
    chain: int = 1
    plot: tuple[str, ...] = ()
    path: Path | None = None     # the sweep file itself

    @property
    def swept_keys(self) -> tuple[str, ...]:
        """Every key that varies in some block, in order of first appearance."""
        keys: dict[str, None] = {}
        for block in self.blocks:
            keys.update(dict.fromkeys(block.values))
        return tuple(keys)


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    index: position in the sweep (0-based); id: ``<index>-<hash of the inputs>`` (stable: the
    same sweep file gives the same ids); inputs: the swept values as written {key: value};
    speed [m/s]; overrides: the dotted config keys of this case (``set:`` plus swept, derived
    keys expanded); chain: warm-start chain number (cases of one chain run in order on one
    worker, each starting from the previous one's solution).
    """

    index: int
    id: str
    inputs: dict[str, Any]
    speed: float
    overrides: dict[str, Any]
    stages: str
    chain: int
    block: int = 0
    meta: dict[str, Any] = field(default_factory=dict)


def _closest(key: str, allowed: Sequence[str]) -> str:
    near = difflib.get_close_matches(key, allowed, n=3)
    return f" (did you mean {', '.join(near)}?)" if near else ""


def check_key(key: Any, where: str) -> str:
    """A sweepable key (config key or derived key), else ConfigError naming it."""
    allowed = [*DERIVED_KEYS, *known_keys()]
    if not isinstance(key, str) or key not in allowed:
        raise ConfigError(f"unknown key {key!r} in {where}: expected a dotted config key "
                          f"(e.g. thrust.max_vertical_grf) or one of {', '.join(DERIVED_KEYS)}"
                          + (_closest(key, allowed) if isinstance(key, str) else ""))
    return key


def check_speed(value: Any, where: str = "speed") -> float:
    """An approach speed [m/s] in (0, 12], else ConfigError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(float(value)) or not 0.0 < float(value) <= MAX_SPEED:
        raise ConfigError(f"{where}={value!r} is not allowed: expected a number in "
                          f"(0, {MAX_SPEED:g}] m/s")
    return float(value)


def _parse_block(raw: Any, where: str) -> SweepBlock:
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{where}={raw!r} is not allowed: expected a mapping with keys "
                          "mode and values")
    unknown = sorted(set(raw) - set(BLOCK_KEYS))
    if unknown:
        raise ConfigError(f"unknown key {where}.{unknown[0]!r}: allowed keys are "
                          + ", ".join(BLOCK_KEYS))
    mode = raw.get("mode", "grid")
    if mode not in MODES:
        raise ConfigError(f"{where}.mode={mode!r} is not allowed: expected one of "
                          + ", ".join(repr(m) for m in MODES))
    values = raw.get("values")
    if not isinstance(values, Mapping) or not values:
        raise ConfigError(f"{where}.values={values!r} is not allowed: expected a non-empty "
                          "mapping {key: [values, ...]}")
    out: dict[str, tuple[Any, ...]] = {}
    for key, vals in values.items():
        check_key(key, f"{where}.values")
        if not isinstance(vals, (list, tuple)) or len(vals) == 0:
            raise ConfigError(f"{where}.values.{key}={vals!r} is not allowed: expected a "
                              "non-empty list of values")
        out[key] = tuple(vals)
    if mode == "zip":
        lengths = {k: len(v) for k, v in out.items()}
        if len(set(lengths.values())) > 1:
            shown = ", ".join(f"{k} has {n}" for k, n in lengths.items())
            raise ConfigError(f"{where}: mode 'zip' needs lists of equal length, but {shown} "
                              "values")
    return SweepBlock(mode, out)


def parse_sweep(data: Mapping[str, Any], origin: Path | None = None,
                extra_set: Mapping[str, Any] | None = None, base: Path | None = None) -> SweepSpec:
    """Check and parse a sweep mapping (``origin``: the sweep file, for relative paths).

    ``extra_set`` (e.g. the CLI's ``--set``) is added to ``set:``; ``base`` (the CLI's
    ``--config``) replaces the file's ``base:``.
    """
    if not isinstance(data, Mapping):
        raise ConfigError("sweep file is not allowed: expected a YAML mapping at top level")
    unknown = sorted(set(data) - set(TOP_LEVEL_KEYS))
    if unknown:
        raise ConfigError(f"unknown key {unknown[0]!r} in the sweep file: allowed keys are "
                          + ", ".join(TOP_LEVEL_KEYS) + _closest(str(unknown[0]), TOP_LEVEL_KEYS))
    folder = origin.parent if origin is not None else Path.cwd()
    if base is None:
        raw_base = data.get("base", "default")
        if raw_base in (None, "default"):
            base = None
        elif isinstance(raw_base, str):
            base = (folder / raw_base).resolve()
            if not base.is_file():
                raise ConfigError(f"base={raw_base!r} is not allowed: no such file {base}")
        else:
            raise ConfigError(f"base={raw_base!r} is not allowed: expected 'default' or a path")
    fixed_raw = data.get("set") or {}
    if not isinstance(fixed_raw, Mapping):
        raise ConfigError(f"set={fixed_raw!r} is not allowed: expected a mapping {{key: value}}")
    fixed = {check_key(k, "set"): v for k, v in fixed_raw.items()}
    for k, v in (extra_set or {}).items():
        fixed[check_key(k, "--set")] = v
    raw_blocks = data.get("sweep")
    if raw_blocks is None:
        raise ConfigError("sweep is missing: expected a block {mode: grid|zip, values: {key: "
                          "[...]}} or a list of blocks")
    if isinstance(raw_blocks, Mapping):
        raw_blocks = [raw_blocks]
    if not isinstance(raw_blocks, list) or not raw_blocks:
        raise ConfigError(f"sweep={raw_blocks!r} is not allowed: expected a block or a "
                          "non-empty list of blocks")
    blocks = tuple(_parse_block(b, "sweep" if len(raw_blocks) == 1 else f"sweep[{i}]")
                   for i, b in enumerate(raw_blocks))
    for i, block in enumerate(blocks):
        both = sorted(set(block.values) & set(fixed))
        if both:
            raise ConfigError(f"key {both[0]!r} is both in set and swept in sweep block {i}: "
                              "give it in one place")
        if "speed" not in block.values and "speed" not in fixed:
            raise ConfigError("speed is missing: give the approach speed [m/s] in set: or in "
                              f"sweep block {i}")
    stages = data.get("stages", "full")
    if stages not in STAGES:
        raise ConfigError(f"stages={stages!r} is not allowed: expected one of "
                          + ", ".join(repr(s) for s in STAGES))
    timeout = data.get("timeout")
    if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                or not timeout > 0):
        raise ConfigError(f"timeout={timeout!r} is not allowed: expected a number of seconds "
                          "> 0 or null")
    chain = data.get("chain", 1)
    if isinstance(chain, bool) or not isinstance(chain, int) or chain < 1:
        raise ConfigError(f"chain={chain!r} is not allowed: expected an integer >= 1")
    plot = data.get("plot") or ()
    plot = (plot,) if isinstance(plot, str) else plot
    from ljump.studies.figures import FIGURES

    if not isinstance(plot, (list, tuple)) or any(p not in FIGURES for p in plot):
        raise ConfigError(f"plot={data.get('plot')!r} is not allowed: expected one or more of "
                          + ", ".join(FIGURES))
    name = data.get("name") or (origin.stem if origin is not None else "sweep")
    return SweepSpec(name=str(name), base=base, fixed=fixed, blocks=blocks, stages=stages,
                     timeout=None if timeout is None else float(timeout), chain=chain,
                     plot=tuple(plot), path=origin)


def load_sweep(path: str | Path, extra_set: Mapping[str, Any] | None = None,
               base: str | Path | None = None) -> SweepSpec:
    """Read and parse a sweep file (see :func:`parse_sweep`)."""
    p = Path(path).resolve()
    return parse_sweep(read_yaml(p), p, extra_set, None if base is None else Path(base).resolve())


def expand_overrides(values: Mapping[str, Any]) -> tuple[float | None, dict[str, Any]]:
    """(speed, dotted config overrides) of a mapping of sweep keys (derived keys expanded)."""
    speed = values.get("speed")
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key == "speed":
            continue
        if key == "takeoff_angle_deg":
            if value is None:
                out["thrust.min_takeoff_angle"] = None
                out["thrust.max_takeoff_angle"] = None
            else:
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ConfigError(f"takeoff_angle_deg={value!r} is not allowed: expected "
                                      "a number of degrees in [-90, 90] or null")
                angle = math.radians(float(value))
                out["thrust.min_takeoff_angle"] = angle
                out["thrust.max_takeoff_angle"] = angle
        else:
            out[key] = value
    return speed, out


def _block_rows(block: SweepBlock) -> list[dict[str, Any]]:
    keys = list(block.values)
    if block.mode == "zip":
        return [dict(zip(keys, row)) for row in zip(*block.values.values())]
    return [dict(zip(keys, row)) for row in itertools.product(*block.values.values())]


def case_hash(speed: float, overrides: Mapping[str, Any], stages: str) -> str:
    """Short stable hash of what a case computes (8 hex digits)."""
    text = json.dumps({"speed": speed, "overrides": sorted(overrides.items()), "stages": stages},
                      sort_keys=True, default=repr)
    return hashlib.sha1(text.encode()).hexdigest()[:8]


def expand_cases(spec: SweepSpec) -> tuple[Case, ...]:
    """All cases of a sweep, in order (blocks concatenated; grid: first key slowest).

    Chains: consecutive cases of one block cut into runs of at most ``spec.chain`` cases (a
    block's neighbours differ in one swept value, so each is a good start for the next).
    """
    cases: list[Case] = []
    chain_id = -1
    for b, block in enumerate(spec.blocks):
        run_len = spec.chain  # a new block starts a new chain
        for row in _block_rows(block):
            values = {**spec.fixed, **row}
            speed, overrides = expand_overrides(values)
            speed_f = check_speed(speed, f"speed (case {len(cases)})")
            if run_len >= spec.chain:
                chain_id += 1
                run_len = 0
            run_len += 1
            index = len(cases)
            cid = f"{index:04d}-{case_hash(speed_f, overrides, spec.stages)}"
            cases.append(Case(index=index, id=cid, inputs=dict(row), speed=speed_f,
                              overrides=overrides, stages=spec.stages, chain=chain_id, block=b))
    return tuple(cases)


def case_config(spec: SweepSpec, case: Case) -> Config:
    """The validated config of one case (ConfigError naming the case and the key)."""
    try:
        return load_config(spec.base, extra=case.overrides)
    except ConfigError as exc:
        shown = ", ".join(f"{k}={v!r}" for k, v in case.inputs.items())
        raise ConfigError(f"sweep case {case.index} ({shown}): {exc}") from None


def validate_cases(spec: SweepSpec) -> tuple[Case, ...]:
    """Expand the sweep and build every case's config; raise on the first invalid one."""
    cases = expand_cases(spec)
    if not cases:
        raise ConfigError("the sweep has no cases")
    for case in cases:
        case_config(spec, case)
    return cases


def base_label(spec: SweepSpec) -> str:
    """The base config's path as text (for sweep.json)."""
    return str(spec.base if spec.base is not None else DEFAULT_CONFIG_PATH)
