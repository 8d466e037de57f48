"""What the command line promises scripts (DESIGN.md, "Command-line conventions"): the exit
codes and the ``--json`` answer, exactly one JSON object on one line, alone on stdout.

``carrot_mav.app.cli.main`` makes one ``JsonOutput`` per call and hands it to the command as
``args.json_out``; the object, not a module global, remembers whether the answer has been
written, so the CLI's error handler adds a failure object only when the command wrote none.
Commands import their exit codes from here, never from the CLI module that loads them.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping
from typing import TextIO

EXIT_OK = 0
"""The operation succeeded."""
EXIT_FAILED = 1
"""The operation failed: mission not completed, upload rejected, link timeout."""
EXIT_BAD_INPUT = 2
"""Bad input (file, flag, config): one clear line on stderr, no traceback."""


class JsonOutput:
    """The one JSON answer of one command-line run.

    ``stream`` defaults to whatever ``sys.stdout`` is when the answer is written (so a test
    that captures stdout sees it). A second ``emit`` is a programming error: it raises
    instead of breaking the one-object contract.
    """

    __slots__ = ("_emitted", "_stream")

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream
        self._emitted = False

    @property
    def emitted(self) -> bool:
        """True once the answer has been written."""
        return self._emitted

    def emit(self, answer: Mapping[str, object]) -> None:
        """Write ``answer`` as one JSON line (NaN refused, numpy scalars as plain numbers)."""
        if self._emitted:
            raise RuntimeError("--json answers with exactly one object: a second one was about to be written")
        stream = self._stream if self._stream is not None else sys.stdout
        stream.write(json.dumps(answer, allow_nan=False, default=_json_default) + "\n")
        stream.flush()
        self._emitted = True


def _json_default(value: object) -> object:
    item = getattr(value, "item", None)  # numpy scalars
    if callable(item):
        return item()
    raise TypeError(f"not JSON serialisable: {value!r}")
