"""Entry point of the ``robodraw`` command: builds the parser from ``robodraw.commands``."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from robodraw.commands import COMMANDS


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robodraw",
        description="Iterative, vision-corrected robot drawing: plan, execute, rectify, correct.",
    )
    parser.add_argument("--version", action="version", version="robodraw 0.1.0")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"robodraw.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"robodraw.commands.{name}":
                continue  # a command not built yet is simply absent from the parser
            raise
        mod.register(sub)
    return parser


#: exit statuses: 0 done (accepted or not), 1 a check found something to fix (``hardware
#: check``), 2 bad input or configuration, 3 the robot faulted (an execution was aborted),
#: 130 interrupted
EXIT_ERROR = 2
EXIT_FAULT = 3


def main(argv: Sequence[str] | None = None) -> int:
    from robodraw_core import records
    from robodraw_core.errors import RobodrawError

    parser = build_parser()
    args = parser.parse_args(argv)
    # what records store as their command: this call's arguments, not the host process's
    records.set_command(["robodraw", *(sys.argv[1:] if argv is None else argv)])
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except RobodrawError as exc:
        print(f"robodraw {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print(f"robodraw {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
