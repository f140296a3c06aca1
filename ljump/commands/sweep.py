"""``ljump sweep SWEEP.yaml --out DIR``: run a sweep of cases in parallel (or on Dask).

The sweep file format is described in :mod:`ljump.studies.sweep`. ``--config FILE`` replaces
the sweep file's ``base:``, and every ``--set KEY=VALUE`` is added to its ``set:`` (a key may
not be both set and swept). Exit status: 0 if every case succeeded, 1 if any failed or timed
out (each is recorded in ``DIR/cases/<id>.json`` and ``DIR/results.csv``), 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register 'sweep'."""
    p = subparsers.add_parser("sweep", help="run a sweep of cases from a YAML file, in parallel "
                              "or on a Dask cluster")
    p.add_argument("sweep_config", metavar="SWEEP.yaml",
                   help="sweep file: base config, set: overrides, sweep: grid/zip blocks")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="output directory: sweep.json, cases/<id>.json, results.csv, figures")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: all cores)")
    p.add_argument("--resume", action="store_true",
                   help="continue a sweep in DIR: run only the cases not yet recorded")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run on the Dask distributed scheduler at ADDRESS, e.g. tcp://host:8786")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args: argparse.Namespace, config: Any) -> int:
    """Validate the whole sweep, run what is missing, print a one-line summary."""
    from ljump.config import parse_override
    from ljump.errors import ConfigError
    from ljump.studies.runner import run_sweep
    from ljump.studies.sweep import load_sweep

    del config  # each case builds its own config from the sweep's base and overrides
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers={args.workers!r} is not allowed: expected an integer >= 1")
    if args.scheduler is not None and args.workers is not None:
        raise ConfigError("--workers and --scheduler are exclusive: the Dask cluster has its "
                          "own workers")
    extra = dict(parse_override(text) for text in args.overrides)
    spec = load_sweep(args.sweep_config, extra_set=extra, base=args.config)
    report = run_sweep(spec, args.out, workers=args.workers, resume=args.resume,
                       scheduler=args.scheduler, progress=not args.no_progress)
    sys.stdout.write(
        f"sweep {spec.name}: {report.total} cases, {report.succeeded} succeeded, "
        f"{report.failed} failed"
        + (f" ({report.skipped} already done)" if report.skipped else "")
        + f"; {report.ran} ran in {report.elapsed:.1f} s; wrote {report.out / 'results.csv'}"
        + "".join(f", {p.name}" for p in report.figures) + "\n")
    return 0 if report.all_ok else 1
