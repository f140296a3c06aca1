"""``ljump bench``: side-by-side performance table and ``bench.json`` (issue #6)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ljump.errors import ConfigError


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register 'bench'."""
    p = subparsers.add_parser("bench", help="time the optimizer (both transcriptions), the "
                              "paper's single-shooting method, sweeps and the controller")
    p.add_argument("--out", metavar="DIR", default=None, help="write DIR/bench.json here")
    p.add_argument("--quick", action="store_true",
                   help="smoke run under a minute: default transcription, 2 repeats, "
                        "truncated baseline, small sweeps, short simulation")
    p.add_argument("--repeats", type=int, default=None,
                   help="repeats of each in-process timing (default 5; --quick: 2)")
    return p


def run(args: argparse.Namespace, config: Any) -> int:
    """Measure, print the table, write bench.json (with --out)."""
    from dataclasses import replace

    from ljump.bench.harness import BenchSettings, run_bench
    from ljump.bench.report import format_table, write_report

    settings = BenchSettings.quick_settings() if args.quick else BenchSettings()
    if args.repeats is not None:
        if args.repeats < 1:
            raise ConfigError(f"--repeats={args.repeats} is not allowed: expected an integer >= 1")
        settings = replace(settings, repeats=args.repeats,
                           baseline_repeats=min(settings.baseline_repeats, args.repeats))

    def progress(msg: str) -> None:
        sys.stderr.write(f"bench: {msg} ...\n")
        sys.stderr.flush()

    report = run_bench(config, settings, progress)
    sys.stdout.write(format_table(report) + "\n")
    if args.out:
        path = write_report(report, args.out)
        sys.stdout.write(f"wrote {path}\n")
    return 0
