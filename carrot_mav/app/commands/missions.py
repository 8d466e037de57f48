"""``carrot-mav missions [NAME]``: where the missions bundled with the package are installed.

Owns the location of the bundled missions (``carrot_mav/app/missions``, shipped as package
data) for every command that needs one (``demo``'s default mission). One full path a line,
so that an installed copy can feed them to the other commands:
``carrot-mav check "$(carrot-mav missions demo)"``. ``--json``: ``{"directory", "missions":
[{"name", "path"}, ...]}``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from carrot_mav.app.commands._common import UsageError
from carrot_mav.app.output import EXIT_OK
from carrot_mav.lab.compare import suite_files

BUNDLED_MISSIONS_DIR = Path(__file__).resolve().parents[1] / "missions"
"""The installed folder of the bundled mission files (package data)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``missions`` subcommand."""
    parser = subparsers.add_parser(
        "missions", help="list the bundled mission files with their installed paths",
        description="Print the full path of each mission file bundled with carrot-mav, one a line, "
                    "for example: carrot-mav check \"$(carrot-mav missions demo)\"")
    parser.add_argument("name", nargs="?", help="only this mission (file name, with or without its extension)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def bundled_missions() -> list[Path]:
    """The bundled mission files, sorted by name."""
    return suite_files(BUNDLED_MISSIONS_DIR) if BUNDLED_MISSIONS_DIR.is_dir() else []


def run(args: argparse.Namespace) -> int:
    """List the bundled missions (or the one named); an unknown name is bad input."""
    found = bundled_missions()
    if args.name:
        found = [p for p in found if args.name in (p.name, p.stem)]
        if not found:
            known = ", ".join(p.name for p in bundled_missions()) or "none"
            raise UsageError(f"no bundled mission {args.name!r} (bundled: {known})")
    if args.json:
        args.json_out.emit({"directory": str(BUNDLED_MISSIONS_DIR),
                            "missions": [{"name": p.name, "path": str(p)} for p in found]})
    else:
        sys.stdout.writelines(f"{p}\n" for p in found)
    return EXIT_OK
