"""The ``carrot-mav`` command line.

Each subcommand lives in ``carrot_mav/app/commands/<name>.py`` and provides
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.
Conventions (DESIGN.md): ``--json`` prints exactly one JSON object on stdout; logs go
to stderr; exit 0 success, 1 the operation failed, 2 bad input (one line, no traceback).
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import os
import sys
from collections.abc import Sequence

from carrot_mav.core.errors import CarrotMavError, LinkTimeout, ProtocolError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2

COMMAND_MODULES = (
    "check",
    "simulate",
    "plot",
    "upload",
    "download",
    "fly",
    "demo",
    "compare",
    "sweep",
)


class _Parser(argparse.ArgumentParser):
    """argparse that exits 2 with one line on a bad flag (argparse's own code is 2 too)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="carrot-mav", description=__doc__.splitlines()[0])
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


_emitted = False


def emit_json(summary: dict) -> None:
    """Print ``summary`` as one JSON line on stdout (the only thing on stdout)."""
    global _emitted
    sys.stdout.write(json.dumps(summary, allow_nan=False, default=_json_default) + "\n")
    sys.stdout.flush()
    _emitted = True


def _json_default(value: object) -> object:
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    raise TypeError(f"not JSON serialisable: {value!r}")


def exit_code_for(error: CarrotMavError) -> int:
    """Link and protocol failures are failed operations (1); the rest is bad input (2)."""
    return EXIT_FAILED if isinstance(error, (LinkTimeout, ProtocolError)) else EXIT_BAD_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    global _emitted
    _emitted = False
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    try:
        return int(args.func(args))
    except CarrotMavError as exc:
        code = exit_code_for(exc)
        if code == EXIT_FAILED and getattr(args, "json", False) and not _emitted:
            # a failed operation still answers --json (bad input answers on stderr only)
            emit_json({"ok": False, "completed": False, "error": str(exc)})
        sys.stderr.write(f"carrot-mav {args.command}: error: {exc}\n")
        return code
    except KeyboardInterrupt:
        sys.stderr.write(f"carrot-mav {args.command}: interrupted\n")
        return EXIT_FAILED
    except BrokenPipeError:  # stdout closed early (`| head`): stop quietly, no traceback at exit either
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_FAILED


if __name__ == "__main__":
    # run the imported module's main, so that commands and this entry share one state
    # (``python -m carrot_mav.app.cli`` would otherwise hold two copies of this module)
    from carrot_mav.app import cli as _cli

    sys.exit(_cli.main())
