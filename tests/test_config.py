"""Configuration: defaults load, strict validation, dotted overrides."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ljump.config import DEFAULT_CONFIG_PATH, Config, known_keys, load_config, to_dict
from ljump.errors import ConfigError

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"


def test_default_yaml_matches_paper_tables() -> None:
    cfg = load_config()
    assert cfg.model.m1 == pytest.approx(58.1) and cfg.model.m2 == pytest.approx(14.5)
    assert cfg.model.d2 == pytest.approx(10 ** 8.5)
    assert cfg.thrust.bounds.theta == pytest.approx((0.0, math.pi / 4))
    assert cfg.thrust.bounds.k_s == pytest.approx((10e3, 100e3))
    assert cfg.thrust.max_vertical_grf == 4000.0
    assert cfg.thrust.min_com_height == 0.72
    assert cfg.thrust.max_liftoff_leg_length == 1.0
    assert cfg.landing.min_touchdown_leg_length == 0.85


def test_default_yaml_sets_every_key() -> None:
    """Every leaf key of the tree appears in default.yaml, so the file documents them all."""
    import yaml

    data = yaml.safe_load(DEFAULT_CONFIG_PATH.read_text())

    def has(tree: dict, dotted: str) -> bool:
        node = tree
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                return False
            node = node[part]
        return True

    missing = [k for k in known_keys() if not has(data, k)]
    assert not missing, f"keys missing from default.yaml: {missing}"


def test_defaults_equal_dataclass_defaults() -> None:
    assert to_dict(load_config()) == to_dict(Config())


def test_override_dotted_key() -> None:
    cfg = load_config(overrides=["thrust.max_vertical_grf=3500", "thrust.bounds.l_td=[0.7, 0.95]"])
    assert cfg.thrust.max_vertical_grf == 3500.0
    assert cfg.thrust.bounds.l_td == (0.7, 0.95)


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("thrust.max_vertical_grf=-5", "thrust.max_vertical_grf=-5"),
        ("thrust.max_vertical_grf=abc", "expected a number"),
        ("thrust.nonsense=1", "unknown key 'thrust.nonsense'"),
        ("thrust.grf_limit=both", "one of 'spring', 'total'"),
        ("thrust.bounds.l_td=[0.9, 0.8]", "lower bound exceeds upper bound"),
        ("transcription.intervals=2.5", "expected a integer"),
        ("model.m1=0", "model.m1=0"),
        ("nokey", "expected KEY=VALUE"),
    ],
)
def test_bad_values_name_key_value_and_allowed(override: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(overrides=[override])
    message = str(info.value)
    assert fragment in message
    assert "\n" not in message


def test_unknown_file_and_bad_yaml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot be read"):
        load_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("thrust: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(bad)


def test_config_file_then_overrides(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("thrust:\n  max_vertical_grf: 3000\n  grf_limit: total\n")
    cfg = load_config(path, ["thrust.max_vertical_grf=3200"])
    assert cfg.thrust.max_vertical_grf == 3200.0
    assert cfg.thrust.grf_limit == "total"
    assert cfg.model.m1 == pytest.approx(58.1)  # untouched sections keep defaults


def test_config_is_frozen() -> None:
    cfg = load_config()
    with pytest.raises(Exception):
        cfg.thrust.max_vertical_grf = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("path", sorted(CONFIG_DIR.glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_config_loads(path: Path) -> None:
    """Base configs load as a Config; sweep/study configs are checked by the sweep tests."""
    import yaml

    data = yaml.safe_load(path.read_text())
    if isinstance(data, dict) and "sweep" in data:
        pytest.skip("sweep config: validated in test_sweep")
    load_config(path)
