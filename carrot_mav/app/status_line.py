"""The companion's periodic status while it follows: with ``--status-line`` one stderr line
rewritten every half second, otherwise a log line (INFO) every ten seconds.

This module owns the rate and where the text goes; the text itself is
carrot_mav.app.flight_record.status_text, and the loop that calls is carrot_mav.app.companion.
"""

from __future__ import annotations

import logging
import math
import sys

log = logging.getLogger(__name__)

LINE_PERIOD_S = 0.5
"""Link seconds between two rewrites of the stderr status line."""
LOG_PERIOD_S = 10.0
"""Link seconds between two status log lines (without the status line)."""
LINE_WIDTH = 110
"""Characters of the stderr status line (cut or padded to it)."""


class StatusLine:
    """The status of one flight; ``on_stderr``: the rewritten line instead of log lines."""

    def __init__(self, *, on_stderr: bool) -> None:
        self.on_stderr = on_stderr
        self._last_s = -math.inf

    def due(self, now_s: float) -> bool:
        """True (and the period starts again) when a status is due at link time ``now_s``."""
        if now_s - self._last_s < (LINE_PERIOD_S if self.on_stderr else LOG_PERIOD_S):
            return False
        self._last_s = now_s
        return True

    def show(self, text: str) -> None:
        """Write one status text where it goes."""
        if self.on_stderr:
            sys.stderr.write("\r" + text[:LINE_WIDTH].ljust(LINE_WIDTH))
            sys.stderr.flush()
        else:
            log.info("%s", text)
