"""`ljump optimize` end to end: outputs, and the infeasible case (exit 2, nothing written)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def _ljump(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ljump.cli", *args], capture_output=True,
                          text=True, timeout=600)


def test_optimize_writes_result_trajectory_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "jump"
    proc = _ljump("optimize", "--speed", "6", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "Table IV" in proc.stdout and "sensitivities" in proc.stdout
    names = {p.name for p in out.iterdir()}
    assert names == {"result.json", "trajectory.npz", "fig5_sagittal.png", "fig6_velocity.png",
                     "fig7_constraints.png"}
    doc = json.loads((out / "result.json").read_text())
    assert doc["speed"] == 6.0 and doc["landing"]["tof_error"] <= 1e-6
    assert doc["thrust"]["solver"]["success"] is True


def test_infeasible_force_bound_is_one_line_exit_2_and_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "infeasible"
    proc = _ljump("optimize", "--speed", "6", "--set", "thrust.max_vertical_grf=300",
                  "--out", str(out))
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1
    assert "Infeasible" in proc.stderr or "status" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (out / "result.json").exists()


def test_bad_speed_is_rejected_before_solving() -> None:
    proc = _ljump("optimize", "--speed", "-2")
    assert proc.returncode == 2 and "speed" in proc.stderr and proc.stderr.count("\n") == 1
