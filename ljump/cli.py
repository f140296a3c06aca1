"""Command-line interface: ``ljump <command> ...``.

Each subcommand lives in ``ljump/commands/<name>.py`` with ``add_parser(subparsers)`` and
``run(args, config) -> int``. Those modules import nothing heavy at import time, so
``ljump --help`` answers quickly; CasADi, MuJoCo and Pinocchio load inside ``run``.

Exit status: 0 success, 2 bad input or infeasible problem (one ``error: ...`` line on stderr,
no traceback), 1 anything else.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import NoReturn, Sequence

from ljump import __version__
from ljump.errors import LjumpError

#: subcommand name -> module; the order is the order of ``ljump --help``.
COMMANDS: tuple[str, ...] = ("optimize", "gait", "sweep", "simulate", "bench")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one ``error:`` line and exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"error: {self.prog.split()[-1]}: {message}\n")
        raise SystemExit(2)


def _common_options() -> argparse.ArgumentParser:
    """Options accepted by every subcommand: --config FILE and --set KEY=VALUE."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", metavar="FILE", default=None,
                        help="YAML config to start from (default: configs/default.yaml)")
    common.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                        dest="overrides",
                        help="override one config key, dotted, e.g. thrust.max_vertical_grf=3500")
    return common


class _Subparsers:
    """Wraps argparse's subparsers so every command gets the common options and our parser."""

    def __init__(self, action: argparse._SubParsersAction, common: argparse.ArgumentParser):
        self._action = action
        self._common = common

    def add_parser(self, name: str, **kwargs: object) -> argparse.ArgumentParser:
        parents = list(kwargs.pop("parents", []))  # type: ignore[arg-type]
        return self._action.add_parser(name, parents=[self._common, *parents], **kwargs)


def build_parser() -> argparse.ArgumentParser:
    """The full ``ljump`` argument parser (cheap: no heavy imports)."""
    parser = _Parser(prog="ljump", description="Maximum-span running long jumps for humanoids "
                     "(Wensing & Orin, ICRA 2014): template optimization and whole-body "
                     "simulation.")
    parser.add_argument("--version", action="version", version=f"ljump {__version__}")
    action = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers = _Subparsers(action, _common_options())
    for name in COMMANDS:
        module = importlib.import_module(f"ljump.commands.{name}")
        sub = module.add_parser(subparsers)
        sub.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ljump`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    try:
        from ljump.config import load_config

        config = load_config(args.config, args.overrides)
        return int(args._run(args, config) or 0)
    except LjumpError as exc:
        sys.stderr.write(f"error: {_one_line(str(exc))}\n")
        return exc.exit_status
    except KeyboardInterrupt:
        sys.stderr.write("error: interrupted\n")
        return 130


def _one_line(text: str) -> str:
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
