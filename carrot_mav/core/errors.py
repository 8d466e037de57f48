"""The package's error hierarchy (every layer raises these; this module owns them all).

Every error a user can cause (bad file, bad flag, bad config) is a subclass of
``CarrotMavError``; the CLI turns those into one clear line and exit code 2.
"""

from __future__ import annotations


class CarrotMavError(Exception):
    """Base class of every error raised on purpose by carrot_mav."""


class ConfigError(CarrotMavError):
    """A configuration value is unknown, of the wrong type or out of range.

    The message starts with the key path, e.g. ``guidance.lookahead_m: must be > 0``.
    """


class MissionFileError(CarrotMavError):
    """A mission file cannot be read or flown.

    ``path`` names the file; ``line`` (1-based text line) or ``item`` (mission item
    index in the file) locates the problem when known.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int | None = None,
        item: int | None = None,
    ) -> None:
        self.message = message
        self.path = path
        self.line = line
        self.item = item
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.path or "<mission>"
        if self.line is not None:
            where += f":{self.line}"
        if self.item is not None:
            where += f" item {self.item}"
        return f"{where}: {self.message}"


class MissionError(CarrotMavError):
    """A mission's items cannot be turned into legs (e.g. DO_JUMP to a missing item)."""


class LinkTimeout(CarrotMavError):
    """The other end of a MAVLink link did not answer in time."""


class ProtocolError(CarrotMavError):
    """A MAVLink protocol exchange broke its rules.

    ``remote`` is True when the other side broke them, False when we did.
    """

    def __init__(self, message: str, *, remote: bool = True) -> None:
        self.remote = remote
        super().__init__(message)
