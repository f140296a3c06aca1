"""Study figures and their summaries from synthetic case records (no solves)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from ljump.studies.figures import FIGURES, save_figure
from ljump.studies.speed import speed_summary
from ljump.studies.takeoff import fig8_summary, fig9_summary

G = 9.81


def record(index: int, speed: float, angle_in: float | None, angle: float, v: float,
           est: float | None, objective: str = "span", status: str = "ok",
           **summary: Any) -> dict[str, Any]:
    inputs: dict[str, Any] = {"takeoff_angle_deg": angle_in}
    overrides: dict[str, Any] = {}
    if objective != "span":
        overrides["thrust.objective"] = objective
        inputs["thrust.objective"] = objective
    vx, vz = v * math.cos(math.radians(angle)), v * math.sin(math.radians(angle))
    sm = {"takeoff_angle_deg": angle, "takeoff_speed": v, "liftoff_vx": vx, "liftoff_vz": vz,
          "span_thrust_estimate": est, "span_total": None if est is None else est - 0.2,
          "stance_time": 0.17, "speed_lost": 0.8, **summary}
    return {"index": index, "id": f"{index:04d}-x", "speed": speed, "inputs": inputs,
            "overrides": overrides, "status": status,
            "summary": sm if status == "ok" else {}}


def fig8_records() -> list[dict[str, Any]]:
    out = [record(i, 6.0, a, a, 6.0, 4.0 - 0.002 * (a - 28.0) ** 2)
           for i, a in enumerate(range(8, 42, 4))]
    out.append(record(len(out), 6.0, None, 28.3, 5.9, 4.01))
    out.append(record(len(out), 6.0, 44.0, 44.0, 5.0, None, status="failed"))
    return out


def test_fig8_summary_finds_the_interior_optimum() -> None:
    s = fig8_summary(fig8_records())
    assert s["best_constrained"][0] == 28.0
    assert s["interior"] is True
    assert s["unconstrained"][:2] == (28.3, 4.01)
    assert s["failed"] == 1
    # a monotone curve has its best at the edge: not interior
    edge = [record(i, 6.0, a, a, 6.0, 3.0 + 0.01 * a) for i, a in enumerate(range(8, 42, 4))]
    assert fig8_summary(edge)["interior"] is False


def fig9_records() -> list[dict[str, Any]]:
    out = []
    for speed, v0 in ((4.0, 5.4), (6.0, 6.8)):
        for a in range(10, 42, 4):
            out.append(record(len(out), speed, a, a, v0 - 0.04 * a, None,
                              objective="takeoff_speed"))
        out.append(record(len(out), speed, None, 30.0, v0 - 1.25, 3.5))
    return out


def test_fig9_summary_frontier_trend_and_graphical_optimum() -> None:
    s = fig9_summary(fig9_records())
    six = s["speeds"]["6"]
    assert six["falling"] is True and six["falling_above_peak"] is True
    assert six["peak"][0] == 10
    assert [p[0] for p in six["frontier"]] == list(range(10, 42, 4))
    # best (2/g) vx vz along v = 6.8 - 0.04 a, computed here independently
    best = max(range(10, 42, 4), key=lambda a: (6.8 - 0.04 * a) ** 2
               * math.sin(2 * math.radians(a)) / G)
    assert six["best_estimate"][0] == best
    assert six["optimum"][0] == 30.0 and six["optimum"][3] == 3.5
    assert six["optimum"][2] == pytest.approx(5.55 ** 2 * math.sin(math.radians(60)) / G)


def test_speed_summary_orders_by_speed_and_checks_the_angle_trend() -> None:
    recs = [record(i, v, None, 40.0 - 2.5 * v, 5.0, 3.0 + 0.2 * v)
            for i, v in enumerate([6.0, 3.0, 8.0, 4.5])]
    s = speed_summary(recs)
    assert [r["speed"] for r in s["rows"]] == [3.0, 4.5, 6.0, 8.0]
    assert s["angle_rises_as_speed_falls"] is True
    recs.append(record(9, 5.0, None, 10.0, 5.0, 3.5))  # breaks the trend
    recs.append(record(10, 7.0, None, 0.0, 0.0, None, status="failed"))
    s = speed_summary(recs)
    assert s["angle_rises_as_speed_falls"] is False and s["failed"] == [7.0]


@pytest.mark.parametrize("name, records", [("fig8", fig8_records()), ("fig9", fig9_records()),
                                           ("speed", [record(i, v, None, 40 - 2 * v, 5.0, 3.0)
                                                      for i, v in enumerate([3.0, 5.0, 8.0])])])
def test_figures_are_written_as_png_with_a_summary(tmp_path: Path, name: str,
                                                   records: list[dict[str, Any]]) -> None:
    path = save_figure(name, records, tmp_path)
    assert path.name == FIGURES[name][3]
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000  # axes, text, curves
    summary = json.loads(path.with_name(path.stem + "_summary.json").read_text())
    assert summary
    assert not list(tmp_path.glob(".*"))  # nothing half-written left behind
