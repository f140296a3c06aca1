"""Running sweeps: failure recording, timeouts, resume after kill -9, Dask equals local.

Cases are thrust-only on a coarse mesh (about 2 s each) so the file stays near a minute.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from ljump.studies.runner import run_sweep
from ljump.studies.sweep import load_sweep

REPO = Path(__file__).resolve().parents[1]
COARSE = {"speed": 6.0, "transcription.intervals": 16, "transcription.graded_intervals": 6}


def write_sweep(path: Path, values: dict[str, list[Any]], **extra: Any) -> Path:
    data = {"set": dict(COARSE), "stages": "thrust",
            "sweep": {"mode": "grid", "values": values}, **extra}
    path.write_text(yaml.safe_dump(data))
    return path


def cli(*args: str, **kwargs: Any) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ljump.cli", "sweep", *args, "--no-progress"],
                          cwd=REPO, capture_output=True, text=True, timeout=300, **kwargs)


def csv_rows(out: Path) -> list[dict[str, str]]:
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def case_files(out: Path) -> list[Path]:
    return sorted(p for p in (out / "cases").iterdir() if not p.name.startswith("."))


def test_infeasible_case_is_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    sweep = write_sweep(tmp_path / "s.yaml", {"thrust.max_vertical_grf": [300.0, 4000.0]})
    out = tmp_path / "out"
    proc = cli(str(sweep), "--out", str(out), "--workers", "1")
    assert proc.returncode == 1, proc.stderr
    rows = csv_rows(out)
    assert [r["status"] for r in rows] == ["failed", "ok"]
    assert rows[0]["error"] and rows[0]["span_thrust_estimate"] == ""
    assert float(rows[1]["span_thrust_estimate"]) > 2.0
    failed = json.loads(case_files(out)[0].read_text())
    assert failed["status"] == "failed" and failed["error_type"] in ("InfeasibleError",
                                                                     "SolverError")
    assert "1 failed" in proc.stdout


def test_case_over_its_timeout_is_killed_and_recorded(tmp_path: Path) -> None:
    spec = load_sweep(write_sweep(tmp_path / "s.yaml", {"thrust.max_vertical_grf": [4000.0]},
                                  timeout=0.5))
    start = time.perf_counter()
    report = run_sweep(spec, tmp_path / "out", workers=1, progress=False)
    assert time.perf_counter() - start < 20.0  # killed, not waited for
    assert report.failed == 1 and not report.all_ok
    record = json.loads(case_files(tmp_path / "out")[0].read_text())
    assert record["status"] == "timeout" and "0.5" in record["error"]


def test_bad_input_exits_2_before_any_case_runs(tmp_path: Path) -> None:
    sweep = write_sweep(tmp_path / "s.yaml", {"thrust.max_vertical_grf": [4000.0, -1.0]})
    proc = cli(str(sweep), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and "thrust.max_vertical_grf=-1.0" in proc.stderr
    assert not (tmp_path / "out").exists()
    # an out directory holding a sweep is not silently reused
    good = write_sweep(tmp_path / "g.yaml", {"thrust.max_vertical_grf": [4000.0]}, timeout=0.1)
    assert cli(str(good), "--out", str(tmp_path / "o2")).returncode == 1  # timed out
    again = cli(str(good), "--out", str(tmp_path / "o2"))
    assert again.returncode == 2 and "--resume" in again.stderr
    other = write_sweep(tmp_path / "h.yaml", {"thrust.max_vertical_grf": [3900.0]})
    assert "different sweep" in cli(str(other), "--out", str(tmp_path / "o2"), "--resume").stderr


def test_resume_after_kill_9_runs_each_case_exactly_once(tmp_path: Path) -> None:
    values = {"thrust.max_vertical_grf": [3300.0 + 200.0 * i for i in range(8)]}
    sweep = write_sweep(tmp_path / "s.yaml", values)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "ljump.cli", "sweep", str(sweep), "--out", str(out),
           "--workers", "1", "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        if (out / "cases").exists() and len(case_files(out)) >= 2:
            break
        time.sleep(0.05)
    workers = children(proc.pid)
    assert workers, "no worker process found"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.name: p.read_bytes() for p in case_files(out)}
    assert 2 <= len(before) < 8, "the sweep was not killed midway"
    # its worker dies with it (PR_SET_PDEATHSIG): no orphan keeps computing or writing
    deadline = time.monotonic() + 5
    while any(Path(f"/proc/{pid}").exists() and not zombie(pid) for pid in workers):
        assert time.monotonic() < deadline, "worker outlived the killed sweep"
        time.sleep(0.05)
    assert {p.name for p in case_files(out)} == set(before)

    done = cli(str(sweep), "--out", str(out), "--workers", "1", "--resume")
    assert done.returncode == 0, done.stderr
    assert f"({len(before)} already done)" in done.stdout
    files = case_files(out)
    assert len(files) == 8
    for p in files:  # the cases done before the kill were not recomputed
        if p.name in before:
            assert p.read_bytes() == before[p.name]
    rows = csv_rows(out)
    assert [int(r["index"]) for r in rows] == list(range(8))
    assert len({r["id"] for r in rows}) == 8
    assert [float(r["thrust.max_vertical_grf"]) for r in rows] == values[
        "thrust.max_vertical_grf"]
    assert all(r["status"] == "ok" for r in rows)
    spans = [float(r["span_thrust_estimate"]) for r in rows]
    assert spans == sorted(spans)  # a larger force limit jumps further
    records = [json.loads(p.read_text()) for p in files]
    assert sorted(r["index"] for r in records) == list(range(8))


def test_dask_local_cluster_gives_the_local_results(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    spec = load_sweep(write_sweep(tmp_path / "s.yaml",
                                  {"takeoff_angle_deg": [22.0, 26.0, None]}, chain=2))
    local = run_sweep(spec, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        remote = run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address,
                           progress=False)
    assert local.all_ok and remote.all_ok and remote.total == 3
    a, b = csv_rows(tmp_path / "local"), csv_rows(tmp_path / "dask")
    assert [r["id"] for r in a] == [r["id"] for r in b]
    for ra, rb in zip(a, b):
        for key in ("span_thrust_estimate", "takeoff_angle_deg", "takeoff_speed", "stance_time"):
            assert float(rb[key]) == pytest.approx(float(ra[key]), rel=0, abs=1e-9), key
        assert ra["warm_started"] == rb["warm_started"]
    assert [r["warm_started"] for r in a] == ["False", "True", "False"]
    angles = [float(r["takeoff_angle_deg"]) for r in a]
    assert angles[:2] == pytest.approx([22.0, 26.0], abs=1e-4)  # the constraint holds
