"""run_sweep: validate, skip what is done, run the rest, record each case, draw the figures."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from ljump.studies.store import SweepStore
from ljump.studies.sweep import Case, SweepSpec, validate_cases


@dataclass(frozen=True)
class SweepReport:
    """Outcome of :func:`run_sweep`.

    total: cases in the sweep; skipped: already recorded (``--resume``); ran: computed now;
    succeeded / failed: over all recorded cases; elapsed [s]: wall time of this run;
    figures: files written after the cases.
    """

    out: Path
    total: int
    skipped: int
    ran: int
    succeeded: int
    failed: int
    elapsed: float
    figures: tuple[Path, ...] = ()

    @property
    def all_ok(self) -> bool:
        return self.succeeded == self.total


def make_tasks(spec: SweepSpec, cases: Sequence[Case], done: set[str]) -> list[list[dict[str, Any]]]:
    """The chains of tasks still to run (done cases dropped; a case whose predecessor in its
    chain is already done starts cold)."""
    chains: dict[int, list[dict[str, Any]]] = {}
    previous: dict[int, str] = {}
    for case in cases:
        prev = previous.get(case.chain)
        previous[case.chain] = case.id
        if case.id in done:
            continue
        task = {"id": case.id, "index": case.index, "inputs": case.inputs, "speed": case.speed,
                "overrides": case.overrides, "stages": case.stages,
                "base": None if spec.base is None else str(spec.base),
                "warm_from": prev if prev is not None and prev not in done else None}
        chains.setdefault(case.chain, []).append(task)
    return [chains[k] for k in sorted(chains)]


class _Progress:
    """tqdm bar on stderr: cases done (of all), failed, ETA."""

    def __init__(self, total: int, initial: int, failed: int, enabled: bool) -> None:
        self.failed = failed
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, unit="case", file=sys.stderr,
                            dynamic_ncols=True, smoothing=0.1, desc="sweep")
            self.bar.set_postfix(failed=failed)

    def update(self, ok: bool) -> None:
        if not ok:
            self.failed += 1
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(failed=self.failed)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int | None = None,
              resume: bool = False, scheduler: str | None = None, progress: bool = True,
              on_record: Callable[[dict[str, Any]], None] | None = None) -> SweepReport:
    """Run every case of ``spec`` not yet recorded in ``out``; see the module docstring.

    workers: local worker processes (default: all cores); scheduler: a Dask scheduler address
    instead of local workers. Raises ConfigError before any case runs for a bad case config, a
    bad ``--workers`` / ``--scheduler`` or an ``out`` directory holding another sweep.
    """
    from ljump.studies.executors import DaskExecutor, LocalExecutor

    start = time.perf_counter()
    cases = validate_cases(spec)
    executor: Any = (DaskExecutor(scheduler) if scheduler is not None
                     else LocalExecutor(workers, log_dir=Path(out) / "logs"))
    if isinstance(executor, DaskExecutor):
        executor.connect()  # a bad --scheduler fails before DIR is touched
    store = SweepStore(out)
    try:
        return _run(spec, cases, store, executor, resume, progress, on_record, start)
    finally:
        if isinstance(executor, DaskExecutor):
            executor.close()


def _run(spec: SweepSpec, cases: Sequence[Case], store: SweepStore, executor: Any,
         resume: bool, progress: bool, on_record: Callable[[dict[str, Any]], None] | None,
         start: float) -> SweepReport:
    """The body of :func:`run_sweep` once the executor is ready."""
    out = store.out
    records = store.prepare(spec, cases, resume)
    skipped = len(records)
    store.write_csv(records.values(), spec.swept_keys)
    chains = make_tasks(spec, cases, set(records))
    bar = _Progress(len(cases), skipped, sum(r["status"] != "ok" for r in records.values()),
                    progress)
    ran = 0

    def record(rec: dict[str, Any]) -> None:
        nonlocal ran
        store.write_case(rec)  # first the case file: after this the case is done for resume
        records[rec["id"]] = rec
        store.write_csv(records.values(), spec.swept_keys)
        ran += 1
        bar.update(rec["status"] == "ok")
        if on_record is not None:
            on_record(rec)

    try:
        if chains:
            executor.run(chains, spec.timeout, record)
    finally:
        bar.close()
    figures: list[Path] = []
    if spec.plot:
        from ljump.studies.figures import save_figure

        ordered = [records[c.id] for c in cases if c.id in records]
        figures = [save_figure(name, ordered, Path(out)) for name in spec.plot]
    ok = sum(r["status"] == "ok" for r in records.values())
    return SweepReport(out=Path(out), total=len(cases), skipped=skipped, ran=ran, succeeded=ok,
                       failed=len(records) - ok, elapsed=time.perf_counter() - start,
                       figures=tuple(figures))
