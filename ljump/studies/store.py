"""A sweep's output directory: ``sweep.json``, ``cases/<id>.json``, ``results.csv``.

Every file is written atomically (temporary name, then rename), so after a crash or ``kill -9``
each case file is either complete or absent. Resume therefore only has to list the case files:
a case is done exactly when its file exists (whether it succeeded or failed; delete a failed
case's file to run it again). ``sweep.json`` records the case ids and a fingerprint of the
inputs, so a directory is never resumed with a different sweep.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from pathlib import Path
from typing import Any, Iterable, Sequence

from ljump.config import read_yaml
from ljump.errors import ConfigError
from ljump.io import write_json, write_text
from ljump.studies.sweep import Case, SweepSpec, base_label

#: results.csv columns after the swept inputs (summary keys of ljump.studies.worker.summarize).
SUMMARY_COLUMNS = (
    "span_total", "span_takeoff", "span_flight", "span_touchdown", "span_thrust_estimate",
    "takeoff_angle_deg", "takeoff_speed", "liftoff_vx", "liftoff_vz", "approach_vx",
    "speed_lost", "flight_span_estimate", "stance_time", "peak_grf_spring", "peak_grf_total",
    "theta_deg", "phi_deg", "l_td", "k_s", "b_a", "active_constraints", "thrust_status",
    "thrust_iterations", "landing_status", "landing_iterations", "tof_error")
TAIL_COLUMNS = ("wall_time", "warm_started", "error")


def fingerprint(spec: SweepSpec, cases: Sequence[Case]) -> str:
    """Hash of what the sweep computes: the base config's contents (parsed, so editing its
    comments does not matter), stages, and every case id."""
    base = Path(base_label(spec))
    data = read_yaml(base) if base.is_file() else {}
    blob = json.dumps({"base": data, "stages": spec.stages, "cases": [c.id for c in cases]},
                      sort_keys=True, default=repr)
    return hashlib.sha1(blob.encode()).hexdigest()


class SweepStore:
    """The files of one sweep in directory ``out``."""

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.cases_dir = self.out / "cases"
        self.manifest = self.out / "sweep.json"
        self.csv_path = self.out / "results.csv"

    def case_path(self, case_id: str) -> Path:
        return self.cases_dir / f"{case_id}.json"

    def prepare(self, spec: SweepSpec, cases: Sequence[Case], resume: bool) -> dict[str, Any]:
        """Create the directory (or check it for ``--resume``); the records already there.

        Without ``resume`` the directory must not hold a sweep yet; with it, it must hold this
        same sweep (else ConfigError naming the directory).
        """
        fp = fingerprint(spec, cases)
        if self.manifest.exists():
            if not resume:
                raise ConfigError(f"--out={str(self.out)!r} already holds a sweep: pass --resume "
                                  "to continue it, or choose another directory")
            try:
                old = json.loads(self.manifest.read_text())
            except (OSError, ValueError):
                old = {}
            if old.get("fingerprint") != fp:
                raise ConfigError(f"--out={str(self.out)!r} holds a different sweep (other "
                                  "cases or base config): choose another directory")
        elif self.cases_dir.exists() and any(self.cases_dir.iterdir()):
            raise ConfigError(f"--out={str(self.out)!r} has case files but no sweep.json: "
                              "choose another directory")
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        for stale in self.cases_dir.glob(".*.tmp*"):  # left by a kill during a write
            stale.unlink(missing_ok=True)
        if not self.manifest.exists():
            write_json(self.manifest, {
                "name": spec.name, "sweep_file": None if spec.path is None else str(spec.path),
                "base": base_label(spec), "stages": spec.stages, "fingerprint": fp,
                "swept_keys": list(spec.swept_keys), "fixed": spec.fixed,
                "cases": [{"id": c.id, "index": c.index, "inputs": c.inputs, "speed": c.speed,
                           "chain": c.chain} for c in cases]})
        return self.load(cases)

    def load(self, cases: Sequence[Case]) -> dict[str, Any]:
        """Records of the cases whose files exist {id: record}."""
        records: dict[str, Any] = {}
        for case in cases:
            path = self.case_path(case.id)
            if path.is_file():
                try:
                    records[case.id] = json.loads(path.read_text())
                except ValueError:  # cannot happen with atomic writes; rerun the case if so
                    path.unlink()
        return records

    def write_case(self, record: dict[str, Any]) -> Path:
        """Write one case record atomically."""
        path = self.case_path(str(record["id"]))
        write_json(path, record)
        return path

    def write_csv(self, records: Iterable[dict[str, Any]], swept_keys: Sequence[str]) -> Path:
        """(Re)write results.csv atomically: one row per recorded case, in case order."""
        rows = sorted(records, key=lambda r: int(r["index"]))
        swept_keys = [k for k in swept_keys if k != "speed"]  # speed has its own column
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(["index", "id", "status", *swept_keys, "speed", *SUMMARY_COLUMNS,
                         *TAIL_COLUMNS])
        for r in rows:
            summary = r.get("summary") or {}
            inputs = r.get("inputs") or {}
            writer.writerow([r["index"], r["id"], r["status"],
                             *(_cell(inputs.get(k)) for k in swept_keys), _cell(r.get("speed")),
                             *(_cell(summary.get(k)) for k in SUMMARY_COLUMNS),
                             *(_cell(r.get(k)) for k in TAIL_COLUMNS)])
        write_text(self.csv_path, buf.getvalue())
        return self.csv_path


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return str(value)
