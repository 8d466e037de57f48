"""What the user names to open a link: the ``--connect`` string and the signing key file.

Pure parsing (no sockets, no pymavlink): ``parse_connect_url`` tells a network endpoint
from a serial device and its baud rate; ``signing_key_from_file`` derives the MAVLink 2
signing key from a passphrase file. Both raise ``ConfigError`` naming the bad input;
``carrot_mav.mavlink.link`` opens the connection with what they return.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from carrot_mav.core.errors import ConfigError

NETWORK_PREFIXES = ("udpin:", "udpout:", "udp:", "udpbcast:", "tcp:", "tcpin:")
"""Connection strings that name a network endpoint (anything else must be a serial device)."""


def parse_connect_url(url: str) -> tuple[str, int]:
    """(device, baud) for pymavlink: a network URL as is; ``/dev/ttyUSB0,57600``, ``COM3@115200``
    or ``serial:/dev/ttyACM0`` (57600 baud by default) for a serial port. ConfigError otherwise."""
    if url.startswith(NETWORK_PREFIXES):
        return url, 115200
    device = url.removeprefix("serial:")
    baud = 57600
    for sep in (",", "@"):
        if sep in device:
            device, _, baud_text = device.rpartition(sep)
            try:
                baud = int(baud_text)
            except ValueError:
                raise ConfigError(f"--connect {url}: bad baud rate {baud_text!r}") from None
    if not (device.startswith("/dev/") or device.upper().startswith("COM")):
        raise ConfigError(
            f"--connect {url}: not a connection string (udpin:HOST:PORT, udpout:HOST:PORT, "
            "tcp:HOST:PORT or a serial device such as /dev/ttyUSB0,57600)"
        )
    return device, baud


def signing_key_from_file(path: str | Path) -> bytes:
    """MAVLink 2 signing key: SHA-256 of the file's passphrase (stripped), as MAVProxy's
    ``signing setup PASSPHRASE`` derives it. The key is never logged."""
    try:
        passphrase = Path(path).read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"signing key file {path}: cannot read it ({exc.__class__.__name__})") from None
    if not passphrase:
        raise ConfigError(f"signing key file {path}: empty passphrase")
    return hashlib.sha256(passphrase.encode("utf-8")).digest()
