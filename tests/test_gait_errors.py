"""Bad gait inputs: infeasible settings (the fold), out-of-range settings, bad speeds, CLI."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from ljump.commands import gait as gait_cmd
from ljump.errors import ConfigError, InfeasibleError
from ljump.gait.running import solve_gait, validate_speed
from ljump.gait.settings import GaitSettings
from ljump.templates.params import ModelParams

PARAMS = ModelParams()


def test_tof_height_below_the_fold_is_infeasible() -> None:
    # at 3 m/s the fold of l_td 0.97 m, k_s 20 kN/m lies near 0.927 m
    with pytest.raises(InfeasibleError, match=r"speed 3 m/s.*gait\.tof_height = 0\.9 m.*fold"):
        solve_gait(3.0, replace(GaitSettings(), tof_height=0.90), PARAMS)
    # just above it the gait exists
    gait = solve_gait(3.0, replace(GaitSettings(), tof_height=0.935), PARAMS)
    assert gait.periodicity_error < 1e-8


def test_warm_start_below_the_fold_still_reports_the_fold() -> None:
    """A warm start from a real gait must not turn a missing orbit into a result."""
    good = solve_gait(6.0, GaitSettings(), PARAMS)
    with pytest.raises(InfeasibleError, match=r"speed 6 m/s.*fold"):
        solve_gait(6.0, replace(GaitSettings(), tof_height=0.90), PARAMS, warm_start=good)


def test_too_soft_leg_at_high_speed_is_infeasible() -> None:
    with pytest.raises(InfeasibleError, match=r"speed 8 m/s.*gait\.k_s = 10 kN/m"):
        solve_gait(8.0, replace(GaitSettings(), k_s=10e3), PARAMS)


@pytest.mark.parametrize("key, value, allowed", [
    ("l_td", 0.99, "0.97"), ("k_s", 5e3, "10000"), ("tof_height", 0.1, "0.5"),
    ("step_width", -0.1, "0.0"), ("stance_leg", "middle", "right, left"),
])
def test_out_of_range_settings_raise_config_error(key: str, value: object, allowed: str) -> None:
    with pytest.raises(ConfigError, match=rf"gait\.{key} = .*allowed.*{allowed}"):
        GaitSettings(**{key: value})


@pytest.mark.parametrize("speed", [0, -2, 40, "abc", "nan", float("inf")])
def test_bad_speed_raises_config_error(speed: object) -> None:
    with pytest.raises(ConfigError, match=r"speed = .*allowed 0 < speed <= 12 m/s"):
        validate_speed(speed)
    with pytest.raises(ConfigError):
        solve_gait(speed, GaitSettings(), PARAMS)  # type: ignore[arg-type]


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    gait_cmd.add_parser(parser.add_subparsers())
    return parser.parse_args(["gait", *argv])


def test_cli_rejects_bad_speed_with_config_error() -> None:
    for text in ("0", "-2", "40", "fast"):
        with pytest.raises(ConfigError, match=rf"speed = {text}"):
            gait_cmd.run(_parse(["--speed", text]), SimpleNamespace())


def test_cli_json_and_table(capsys: pytest.CaptureFixture[str]) -> None:
    config = SimpleNamespace(gait=GaitSettings(), model=PARAMS)
    assert gait_cmd.run(_parse(["--speed", "6", "--json"]), config) == 0  # type: ignore[arg-type]
    doc = json.loads(capsys.readouterr().out)
    assert doc["speed"] == 6.0
    for key in ("tof_position", "tof_velocity", "theta", "phi", "l_td", "k_s", "p_hip",
                "touchdown_height", "touchdown_span", "stance_time", "flight_time"):
        assert key in doc["gait"]
    assert gait_cmd.run(_parse(["--speed", "6"]), config) == 0  # type: ignore[arg-type]
    table = capsys.readouterr().out
    assert "kN/m" in table and "deg" in table and "touchdown CoM height" in table


def test_command_module_does_not_import_casadi() -> None:
    code = "import sys, ljump.commands.gait; print('casadi' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_ipopt_infeasibility_is_reported_as_the_fold() -> None:
    """IPOPT started at a real 6 m/s orbit but asked for a TOF below the fold."""
    from ljump.gait import running

    settings = GaitSettings()
    good = solve_gait(6.0, settings, PARAMS)
    sym = running._symbolic(PARAMS, settings.p_hip(), settings.intervals, settings.substeps)
    low = replace(settings, tof_height=0.90)
    q = np.array([good.tof_velocity[1], good.tof_position[1], good.theta, good.phi])
    w0 = running._initial_w(sym, q, 6.0, low)
    assert w0 is not None
    par = np.array([0.90, 6.0, settings.l_td, settings.k_s, -settings.step_width / 2])
    with pytest.raises(InfeasibleError, match=r"fold.*IPOPT: Infeasible_Problem_Detected"):
        running._solve_nlp(sym, w0, par, 6.0, low)
