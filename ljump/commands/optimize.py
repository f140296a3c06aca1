"""`ljump optimize`: not built yet (see the open issues)."""

from __future__ import annotations

import argparse
from typing import Any

from ljump.errors import LjumpError


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the 'optimize' subcommand."""
    return subparsers.add_parser("optimize", help="(not built yet)")


def run(args: argparse.Namespace, config: Any) -> int:
    """Say plainly that this command does not exist yet."""
    raise LjumpError("'ljump optimize' is not built yet")
