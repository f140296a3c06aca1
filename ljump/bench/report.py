"""The bench table (text) and ``bench.json``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ljump.bench.cases import Row
from ljump.bench.harness import BenchReport


def fmt_value(value: float, unit: str) -> str:
    """A number in its row's unit; times in ms below 1 s."""
    if not math.isfinite(value):
        return "-"
    if unit == "s":
        return f"{value * 1e3:.1f} ms" if value < 1.0 else f"{value:.2f} s"
    if unit == "ms":
        return f"{value:.3f} ms"
    if unit == "x":
        return f"{value:.1f}x"
    return f"{value:.1f} {unit}"


def _goal_text(row: Row) -> str:
    if row.goal is None:
        return ""
    bound, sense, unit = row.goal
    mark = {True: "ok", False: "MISS", None: "?"}[row.goal_met]
    return f"{'<=' if sense == 'max' else '>='} {fmt_value(bound, unit)} {mark}"


def format_table(report: BenchReport) -> str:
    """Fixed-width table: row, wall median/min/max, n, CPU median, goal, note."""
    header = ("row", "median", "min", "max", "n", "cpu med", "goal", "note")
    lines: list[tuple[str, ...]] = []
    for row in report.rows:
        st = row.stats
        cpu = "" if row.cpu is None else fmt_value(row.cpu.median, row.cpu.unit)
        if st is None:
            cells = (row.label, "-", "-", "-", "0", cpu, _goal_text(row), row.note)
        else:
            cells = (row.label, fmt_value(st.median, st.unit), fmt_value(st.min, st.unit),
                     fmt_value(st.max, st.unit), str(st.n), cpu, _goal_text(row), row.note)
        lines.append(cells)
    widths = [max(len(c[i]) for c in [header, *lines]) for i in range(len(header) - 1)]

    def fmt(cells: tuple[str, ...]) -> str:
        left = [cells[0].ljust(widths[0])]
        left += [c.rjust(w) for c, w in zip(cells[1:-2], widths[1:-1])]
        left.append(cells[-2].ljust(widths[-1]))
        return "  ".join(left) + "  " + cells[-1]

    m = report.machine
    out = [f"ljump bench ({'quick' if report.settings.quick else 'full'}): "
           f"{m.get('cores')} cores, load {', '.join(f'{x:.1f}' for x in m.get('loadavg', []))},"
           f" casadi {m.get('casadi')}; {report.elapsed:.0f} s", fmt(header),
           fmt(tuple("-" * len(h) for h in header))]
    out += [fmt(c) for c in lines]
    return "\n".join(line.rstrip() for line in out)


def row_dict(row: Row) -> dict[str, Any]:
    """JSON form of one row (SI units as in the row's unit; NaN becomes null)."""
    st = row.stats
    goal = row.goal
    return {"key": row.key, "label": row.label,
            "unit": None if st is None else st.unit,
            "median": None if st is None else _num(st.median),
            "min": None if st is None else _num(st.min),
            "max": None if st is None else _num(st.max),
            "n": 0 if st is None else st.n,
            "cpu": None if row.cpu is None else {"median": _num(row.cpu.median),
                                                 "min": _num(row.cpu.min),
                                                 "max": _num(row.cpu.max)},
            "goal": None if goal is None else {"bound": goal[0], "sense": goal[1],
                                                "unit": goal[2]},
            "goal_met": row.goal_met, "note": row.note, "detail": row.detail}


def report_dict(report: BenchReport) -> dict[str, Any]:
    """The whole report as ``bench.json`` holds it."""
    import dataclasses
    import datetime

    return {"created": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "settings": dataclasses.asdict(report.settings), "machine": report.machine,
            "elapsed": report.elapsed, "errors": report.errors,
            "rows": [row_dict(r) for r in report.rows]}


def write_report(report: BenchReport, out: str | Path) -> Path:
    """Write ``out/bench.json`` atomically; returns its path."""
    from ljump.io import write_json

    path = Path(out) / "bench.json"
    write_json(path, report_dict(report))
    return path


def _num(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
