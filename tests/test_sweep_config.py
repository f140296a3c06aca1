"""Sweep files: validation (keys, values, modes, zip lengths), grid/zip expansion, stable ids."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from ljump.errors import ConfigError
from ljump.studies.runner import make_tasks
from ljump.studies.sweep import (SweepSpec, expand_cases, load_sweep, parse_sweep,
                                 validate_cases)

REPO = Path(__file__).resolve().parents[1]


def spec(**data: Any) -> SweepSpec:
    data.setdefault("set", {"speed": 6.0})
    return parse_sweep(data)


def grid(**values: Any) -> dict[str, Any]:
    return {"mode": "grid", "values": values}


def test_grid_is_cartesian_product_first_key_slowest() -> None:
    s = spec(sweep=grid(**{"thrust.max_vertical_grf": [3500.0, 4000.0],
                           "thrust.min_com_height": [0.70, 0.71, 0.72]}))
    cases = expand_cases(s)
    assert len(cases) == 6
    rows = [(c.inputs["thrust.max_vertical_grf"], c.inputs["thrust.min_com_height"])
            for c in cases]
    assert rows == [(3500.0, 0.70), (3500.0, 0.71), (3500.0, 0.72),
                    (4000.0, 0.70), (4000.0, 0.71), (4000.0, 0.72)]
    assert all(c.speed == 6.0 for c in cases)
    assert cases[4].overrides == {"thrust.max_vertical_grf": 4000.0,
                                  "thrust.min_com_height": 0.71}


def test_zip_pairs_values_elementwise_and_blocks_concatenate() -> None:
    s = spec(set={}, sweep=[{"mode": "zip", "values": {"speed": [4.0, 6.0],
                                                       "thrust.min_com_height": [0.7, 0.72]}},
                            grid(speed=[5.0], takeoff_angle_deg=[10, None])])
    cases = expand_cases(s)
    assert [(c.speed, c.overrides.get("thrust.min_com_height")) for c in cases[:2]] == \
        [(4.0, 0.7), (6.0, 0.72)]
    assert [c.block for c in cases] == [0, 0, 1, 1]
    # the derived key sets both takeoff-angle bounds, in radians; null frees the angle
    assert cases[2].overrides["thrust.min_takeoff_angle"] == pytest.approx(math.radians(10))
    assert cases[2].overrides["thrust.max_takeoff_angle"] == pytest.approx(math.radians(10))
    assert cases[3].overrides["thrust.min_takeoff_angle"] is None
    assert s.swept_keys == ("speed", "thrust.min_com_height", "takeoff_angle_deg")


def test_ids_are_stable_unique_and_depend_on_inputs() -> None:
    a = expand_cases(spec(sweep=grid(**{"thrust.max_vertical_grf": [3500.0, 4000.0]})))
    b = expand_cases(spec(sweep=grid(**{"thrust.max_vertical_grf": [3500.0, 4000.0]})))
    c = expand_cases(spec(set={"speed": 5.0}, sweep=grid(**{"thrust.max_vertical_grf":
                                                          [3500.0, 4000.0]})))
    assert [x.id for x in a] == [x.id for x in b]
    assert len({x.id for x in a}) == 2
    assert a[0].id.startswith("0000-") and a[1].id.startswith("0001-")
    assert a[0].id != c[0].id  # another speed is another case


@pytest.mark.parametrize("data, words", [
    ({"sweep": grid(**{"thrust.max_vertical_gfr": [1.0]})}, ["thrust.max_vertical_gfr",
                                                             "thrust.max_vertical_grf"]),
    ({"sweep": grid(**{"thrust.max_vertical_grf": 4000.0})}, ["thrust.max_vertical_grf",
                                                              "list"]),
    ({"sweep": grid(**{"thrust.max_vertical_grf": []})}, ["non-empty"]),
    ({"sweep": {"mode": "product", "values": {"speed": [6.0]}}, "set": {}}, ["mode",
                                                                          "'grid'", "'zip'"]),
    ({"sweep": {"mode": "zip", "values": {"speed": [4.0, 6.0],
                                          "thrust.min_com_height": [0.7, 0.71, 0.72]}},
      "set": {}}, ["zip", "speed has 2", "thrust.min_com_height has 3"]),
    ({"sweep": grid(**{"thrust.min_com_height": [0.7]}), "set": {}}, ["speed is missing"]),
    ({"sweep": grid(speed=[6.0]), "set": {"speed": 5.0}}, ["speed", "both"]),
    ({"sweep": grid(speed=[6.0]), "set": {}, "stages": "landing"}, ["stages", "'thrust'"]),
    ({"sweep": grid(speed=[6.0]), "set": {}, "colour": 1}, ["colour", "allowed"]),
    ({"sweep": grid(speed=[6.0]), "set": {}, "chain": 0}, ["chain"]),
    ({"sweep": grid(speed=[6.0]), "set": {}, "timeout": -1}, ["timeout"]),
    ({"sweep": grid(speed=[6.0]), "set": {}, "plot": "fig10"}, ["plot", "fig8"]),
    ({"sweep": grid(speed=[6.0]), "set": {}, "base": "nowhere.yaml"}, ["base", "nowhere"]),
    ({"set": {}}, ["sweep is missing"]),
])
def test_bad_sweep_files_are_rejected_naming_the_key(data: dict[str, Any],
                                                     words: list[str]) -> None:
    with pytest.raises(ConfigError) as err:
        parse_sweep(data)
    for word in words:
        assert word in str(err.value)


@pytest.mark.parametrize("values, words", [
    ({"thrust.max_vertical_grf": [4000.0, -5.0]}, ["case 1", "thrust.max_vertical_grf=-5.0"]),
    ({"transcription.method": ["collocation", "euler"]}, ["transcription.method", "'euler'"]),
    ({"speed": [6.0, 40.0]}, ["speed", "40.0"]),
    ({"takeoff_angle_deg": [10, "steep"]}, ["takeoff_angle_deg", "steep"]),
    ({"takeoff_angle_deg": [10, 120]}, ["thrust.min_takeoff_angle"]),
])
def test_bad_case_values_are_rejected_before_any_case_runs(values: dict[str, Any],
                                                           words: list[str]) -> None:
    s = spec(set={} if "speed" in values else {"speed": 6.0}, sweep=grid(**values))
    with pytest.raises(ConfigError) as err:
        validate_cases(s)
    for word in words:
        assert word in str(err.value)


def test_base_path_is_relative_to_the_sweep_file_and_set_reaches_the_config(
        tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_text(yaml.safe_dump({"thrust": {"min_com_height": 0.69}}))
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"base": "base.yaml", "set": {"speed": 6.0},
                                    "sweep": grid(**{"thrust.max_vertical_grf": [3000.0]})}))
    s = load_sweep(path, extra_set={"solver.max_iter": 77})
    assert s.base == (tmp_path / "base.yaml").resolve()
    from ljump.studies.sweep import case_config

    cfg = case_config(s, expand_cases(s)[0])
    assert cfg.thrust.min_com_height == 0.69  # from the base file
    assert cfg.thrust.max_vertical_grf == 3000.0  # swept
    assert cfg.solver.max_iter == 77  # --set


def test_chains_cut_blocks_into_runs_and_resume_starts_cold() -> None:
    s = spec(set={}, chain=2, sweep=[grid(speed=[4.0, 6.0], takeoff_angle_deg=[10, 20, 30]),
                                     grid(speed=[5.0])])
    cases = expand_cases(s)
    assert [c.chain for c in cases] == [0, 0, 1, 1, 2, 2, 3]  # a new block, a new chain
    chains = make_tasks(s, cases, done=set())
    assert [[t["index"] for t in ch] for ch in chains] == [[0, 1], [2, 3], [4, 5], [6]]
    assert [t["warm_from"] for t in chains[0]] == [None, cases[0].id]
    # case 0 done: case 1 has nothing to start from in a resumed run
    resumed = make_tasks(s, cases, done={cases[0].id, cases[3].id})
    assert [[t["index"] for t in ch] for ch in resumed] == [[1], [2], [4, 5], [6]]
    assert [t["warm_from"] for ch in resumed for t in ch] == [None, None, None, cases[4].id,
                                                              None]
    assert [c.chain for c in expand_cases(spec(set={}, sweep=grid(speed=[4.0, 6.0])))] == [0, 1]


def test_every_study_config_in_configs_validates() -> None:
    paths = sorted((REPO / "configs").glob("*.yaml"))
    sweeps = [p for p in paths if "sweep" in (yaml.safe_load(p.read_text()) or {})]
    assert sweeps, "no sweep configs found"
    for path in sweeps:
        assert validate_cases(load_sweep(path))
