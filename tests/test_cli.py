"""CLI contract: fast --help, one-line errors with exit status 2, --config/--set everywhere."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from ljump.cli import COMMANDS, main


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ljump.cli", *args], capture_output=True,
                          text=True, timeout=120)


def test_help_is_fast_and_imports_nothing_heavy() -> None:
    code = ("import sys, time; t=time.perf_counter(); import ljump.cli as c; c.build_parser();"
            "heavy=[m for m in ('casadi','mujoco','pinocchio','proxsuite','matplotlib','scipy')"
            " if m in sys.modules]; print(heavy, time.perf_counter()-t)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    heavy, _, seconds = out.stdout.strip().rpartition(" ")
    assert heavy == "[]", f"--help imports heavy modules: {heavy}"
    assert float(seconds) < 0.5
    start = time.perf_counter()
    proc = _run("--help")
    assert proc.returncode == 0 and "optimize" in proc.stdout
    assert time.perf_counter() - start < 5.0  # whole interpreter start included


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_takes_config_and_set(command: str) -> None:
    proc = _run(command, "--help")
    assert proc.returncode == 0
    assert "--config" in proc.stdout and "--set" in proc.stdout


def test_bad_override_is_one_line_exit_2() -> None:
    proc = _run("gait", "--speed", "6", "--set", "thrust.max_vertical_grf=-1")
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1
    assert "thrust.max_vertical_grf" in proc.stderr and "Traceback" not in proc.stderr


def test_usage_error_is_one_line_exit_2() -> None:
    proc = _run("gait", "--speed", "fast")
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1


def test_main_without_command_returns_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
