"""The carrot-mav command line: the parser, logging set-up, and the one place that turns
errors into exit codes.

Each subcommand lives in ``carrot_mav/app/commands/<name>.py`` and provides
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.
Conventions (DESIGN.md): ``--json`` prints exactly one JSON object on stdout (through
``args.json_out``, see carrot_mav.app.output); logs go to stderr; exit 0 success, 1 the
operation failed, 2 bad input (one line, no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from carrot_mav.app.output import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, JsonOutput
from carrot_mav.core.errors import CarrotMavError, LinkTimeout, ProtocolError

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_OK", "build_parser", "exit_code_for", "main"]

DESCRIPTION = "carrot-mav: fly fixed-wing missions with carrot-chasing guidance over MAVLink."

COMMAND_MODULES = (
    "check",
    "missions",
    "simulate",
    "plot",
    "upload",
    "download",
    "fly",
    "demo",
    "compare",
    "sweep",
    "grid",
)


class _Parser(argparse.ArgumentParser):
    """argparse that exits 2 with one line on a bad flag (argparse's own code is 2 too)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``carrot-mav`` parser with every subcommand registered."""
    parser = _Parser(prog="carrot-mav", description=DESCRIPTION)
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging on stderr")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"carrot_mav.app.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"carrot_mav.app.commands.{name}":
                continue  # not built yet
            raise
        module.register(subparsers)
    return parser


def exit_code_for(error: CarrotMavError) -> int:
    """Link and protocol failures are failed operations (1); the rest is bad input (2)."""
    return EXIT_FAILED if isinstance(error, (LinkTimeout, ProtocolError)) else EXIT_BAD_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command line (``argv`` None: ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.json_out = json_out = JsonOutput()
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    try:
        return int(args.func(args))
    except CarrotMavError as exc:
        code = exit_code_for(exc)
        if code == EXIT_FAILED and getattr(args, "json", False) and not json_out.emitted:
            # a failed operation still answers --json (bad input answers on stderr only)
            json_out.emit({"ok": False, "completed": False, "error": str(exc)})
        sys.stderr.write(f"carrot-mav {args.command}: error: {exc}\n")
        return code
    except KeyboardInterrupt:
        sys.stderr.write(f"carrot-mav {args.command}: interrupted\n")
        return EXIT_FAILED
    except BrokenPipeError:  # stdout closed early (`| head`): stop quietly, no traceback at exit either
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
