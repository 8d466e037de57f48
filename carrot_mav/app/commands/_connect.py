"""Link flags shared by the commands that talk to a vehicle (upload, download, ...)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterator
from contextlib import contextmanager

from carrot_mav.app.commands._common import UsageError
from carrot_mav.core.errors import CarrotMavError
from carrot_mav.mavlink.endpoints import signing_key_from_file
from carrot_mav.mavlink.link import Link
from carrot_mav.mavlink.telemetry import VehicleInfo


def add_link_args(parser: argparse.ArgumentParser, *, timeout_s: float) -> None:
    """Add ``--connect``, ``--timeout-s`` (default ``timeout_s``), signing, our ids and ``--json``."""
    parser.add_argument("--connect", required=True, metavar="URL",
                        help="MAVLink connection: udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
                             "or a serial device such as /dev/ttyUSB0,57600")
    parser.add_argument("--timeout-s", type=float, default=timeout_s, metavar="S",
                        help=f"give up after this many seconds in all (default {timeout_s:g})")
    parser.add_argument("--signing-key-file", metavar="F",
                        help="MAVLink 2 signing: file holding the passphrase (key = its SHA-256, as MAVProxy)")
    parser.add_argument("--source-system", type=int, default=255, metavar="N",
                        help="our MAVLink system id (default 255)")
    parser.add_argument("--source-component", type=int, default=191, metavar="N",
                        help="our MAVLink component id (default 191, onboard computer)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


@contextmanager
def vehicle_link(args: argparse.Namespace) -> Iterator[tuple[Link, VehicleInfo, float]]:
    """Open the link and wait for the autopilot; yields (link, vehicle, deadline on link.now())."""
    if not (math.isfinite(args.timeout_s) and args.timeout_s > 0):
        raise UsageError(f"--timeout-s must be > 0, got {args.timeout_s}")
    key = signing_key_from_file(args.signing_key_file) if args.signing_key_file else None
    link = Link.connect(args.connect, source_system=args.source_system,
                        source_component=args.source_component, signing_key=key)
    try:
        deadline = link.now() + args.timeout_s
        vehicle = link.wait_heartbeat(args.timeout_s)
        yield link, vehicle, deadline
    finally:
        link.close()


@contextmanager
def json_on_failure(args: argparse.Namespace, summary: dict) -> Iterator[dict]:
    """With --json, a failure still prints its one JSON object (then the CLI prints the line)."""
    try:
        yield summary
    except CarrotMavError as exc:
        if args.json and not args.json_out.emitted:
            args.json_out.emit({**summary, "ok": False, "error": str(exc)})
        raise
