"""``python -m sitl``: the fake vehicle, a MAVLink point-mass fixed-wing aircraft.

Starts airborne and armed, 100 m above home, in LOITER (80 m radius; AUTO.LOITER in the
``px4`` personality), so a companion can take over at once; with ``--on-ground``, at rest
on the runway at home (heading ``--heading-deg``), disarmed, in MANUAL, for a mission that
begins with NAV_TAKEOFF. Runs until SIGINT / SIGTERM, or for ``--duration-s`` simulated
seconds. Exit codes: 0 clean stop, 2 bad arguments.
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import math
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from carrot_mav.core.geo import GeoPoint
from sitl.params import ARDUPILOT_TABLE, ParamStore, ParamTable
from sitl.personality import PERSONALITIES, personality
from sitl.px4_params import PX4_TABLE
from sitl.terrain import load_terrain

if TYPE_CHECKING:
    from sitl.autopilot import Autopilot
    from sitl.terrain import Terrain

log = logging.getLogger("sitl")
DEFAULT_HOME = "-35.363261,149.165230,584"  # ArduPilot SITL's CMAC field
DEFAULT_ENDPOINTS = {"px4": ["udpout:127.0.0.1:14540", "udpout:127.0.0.1:14550"]}
"""Where each personality sends by default (PX4 SITL: the API link 14540 and the GCS link 14550)."""
_DEFAULT_ENDPOINT = ["udpout:127.0.0.1:14550"]


def param_table(personality_name: str) -> ParamTable:
    """The parameter set a personality serves."""
    return PX4_TABLE if personality_name == "px4" else ARDUPILOT_TABLE


def _home(text: str) -> GeoPoint:
    parts = text.split(",")
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected LAT,LON[,ALT_M], got {text!r}")
    try:
        values = [float(p) for p in parts]
        if not all(math.isfinite(v) for v in values):
            raise ValueError("not finite")
        return GeoPoint(lat_deg=values[0], lon_deg=values[1], alt_m=values[2] if len(values) == 3 else 0.0)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"bad --home {text!r}: {exc}") from None


def _param(text: str) -> tuple[str, float]:
    """NAME=VALUE (the name is checked against the personality's set later)."""
    name, sep, value = text.partition("=")
    name = name.strip().upper()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"bad value in {text!r}") from None


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m sitl``."""
    p = argparse.ArgumentParser(prog="python -m sitl", description=__doc__.split("\n\n")[0],
                                epilog="Parameters (generic, arduplane): " + ", ".join(
                                    f"{s.name} ({s.doc}, default {s.default:g})" for s in ARDUPILOT_TABLE.specs)
                                + ". Parameters (px4): " + ", ".join(
                                    f"{s.name} ({s.doc}, default {s.default:g})" for s in PX4_TABLE.specs))
    p.add_argument("--endpoint", action="append", metavar="URL",
                   help="pymavlink connection string (udpout:HOST:PORT, udpin:HOST:PORT, tcpin:HOST:PORT, "
                        "serial device...); repeat for several links; default udpout:127.0.0.1:14550 "
                        "(px4: udpout:127.0.0.1:14540 and :14550, as PX4 SITL)")
    p.add_argument("--home", type=_home, default=_home(DEFAULT_HOME), metavar="LAT,LON,ALT_M",
                   help=f"home position, degrees and metres AMSL (default {DEFAULT_HOME}); "
                        "a negative latitude may follow --home directly")
    p.add_argument("--heading-deg", type=_finite_float, default=0.0, help="initial heading [deg] (default 0)")
    p.add_argument("--terrain", type=Path, default=None, metavar="FILE",
                   help="a grid of ground heights for altitudes above terrain (sitl/terrain.py; default flat "
                        "at home's altitude)")
    p.add_argument("--on-ground", action="store_true",
                   help="start at rest on the runway at home, disarmed, in MANUAL (default: airborne in LOITER)")
    p.add_argument("--airspeed-m-s", type=_finite_float, default=None,
                   help="cruise airspeed [m/s] (default: AIRSPEED_CRUISE, 22; px4: FW_AIRSPD_TRIM, 15)")
    p.add_argument("--speedup", type=_finite_float, default=1.0, help="simulated seconds per wall second (default 1)")
    p.add_argument("--wind-speed-m-s", type=_finite_float, default=None, help="wind speed [m/s] (default 0)")
    p.add_argument("--wind-from-deg", type=_finite_float, default=None,
                   help="direction the wind blows from [deg] (meteorological; default 180)")
    p.add_argument("--personality", choices=sorted(PERSONALITIES), default="generic",
                   help="generic (the project's contract), arduplane or px4 (behave as a measured "
                        "ArduPlane / PX4 fixed-wing)")
    p.add_argument("--sysid", type=int, default=None, help="MAVLink system id (default 1)")
    p.add_argument("--param", type=_param, action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter at start (repeatable)")
    p.add_argument("--seed", type=int, default=None, help="seed of the simulated sensor noise")
    p.add_argument("--signing-key-file", type=Path, default=None, metavar="F",
                   help="file holding a signing passphrase; the MAVLink 2 key is its SHA-256 "
                        "(as MAVProxy's 'signing setup'); unsigned commands are then refused")
    p.add_argument("--duration-s", type=_finite_float, default=None,
                   help="stop after this many simulated seconds (default: run until stopped)")
    return p


def preprocess_argv(argv: list[str]) -> list[str]:
    """Join ``--home -35.3,149.1,584`` into ``--home=...`` so argparse does not take the
    negative latitude for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] == "--home" and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append("--home=" + argv[i + 1])
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


def read_signing_key(path: Path) -> bytes:
    """SHA-256 of the passphrase in ``path`` (surrounding white space removed)."""
    passphrase = path.read_text(encoding="utf-8").strip()
    if not passphrase:
        raise ValueError(f"{path}: the signing passphrase is empty")
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def build_params(args: argparse.Namespace) -> ParamStore:
    """The parameter store the command line asks for (personality defaults, flags, then --param)."""
    character = personality(args.personality)
    table = param_table(character.name)
    roles = table.roles
    overrides: dict[str, float] = {roles["turn_efficiency"]: character.turn_efficiency,
                                   roles["acceptance"]: character.wp_radius_m}
    for flag, role in (("airspeed_m_s", "cruise"), ("wind_speed_m_s", "wind_speed"),
                       ("wind_from_deg", "wind_from"), ("sysid", "sysid")):
        if getattr(args, flag) is not None:
            overrides[roles[role]] = float(getattr(args, flag))
    overrides.update(dict(args.param))
    return ParamStore(overrides, table=table)


def _build_autopilot(args: argparse.Namespace, params: ParamStore, terrain: Terrain | None) -> Autopilot:
    """The simulated airframe of the chosen personality and the autopilot that flies it."""
    from sitl.autopilot import Autopilot  # imported late: keeps --help fast
    from sitl.px4 import Px4Vehicle
    from sitl.vehicle import Vehicle

    pers = personality(args.personality)
    kind = Px4Vehicle if pers.is_px4 else Vehicle
    vehicle = kind(home=args.home, personality=pers, tuning=params.tuning(), heading_rad=math.radians(args.heading_deg),
                   on_ground=args.on_ground, terrain=terrain)
    sysid = int(params[param_table(pers.name).roles["sysid"]])
    return Autopilot(vehicle=vehicle, params=params, personality=pers, sysid=sysid, seed=args.seed)


def main(argv: list[str] | None = None) -> int:
    """Run the fake vehicle; the exit code (0 clean stop, 2 bad arguments)."""
    parser = build_parser()
    args = parser.parse_args(preprocess_argv(sys.argv[1:] if argv is None else argv))
    logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="sitl: %(message)s")
    try:
        if args.speedup <= 0:
            raise ValueError("--speedup must be > 0")
        params = build_params(args)
        key = read_signing_key(args.signing_key_file) if args.signing_key_file else None
        terrain = load_terrain(args.terrain, args.home.alt_m) if args.terrain else None
    except (ValueError, OSError) as exc:
        print(f"python -m sitl: error: {exc}", file=sys.stderr)
        return 2
    from sitl.server import SitlServer  # imported late: keeps --help fast

    autopilot = _build_autopilot(args, params, terrain)
    vehicle, pers, sysid = autopilot.vehicle, autopilot.personality, autopilot.sysid
    try:
        endpoints = args.endpoint or DEFAULT_ENDPOINTS.get(pers.name, _DEFAULT_ENDPOINT)
        server = SitlServer(autopilot, endpoints, speedup=args.speedup,
                            signing_key=key, duration_s=args.duration_s)
    except (OSError, ValueError) as exc:
        print(f"python -m sitl: error: cannot open endpoint: {exc}", file=sys.stderr)
        return 2
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: server.stop())
    log.info("%s vehicle, system %d, home %.7f,%.7f,%.1f, speedup %g%s", pers.name, sysid, args.home.lat_deg,
             args.home.lon_deg, args.home.alt_m, args.speedup, ", signing on" if key else "")
    try:
        server.run()
    finally:
        server.close()
        s = autopilot.stats
        log.info("stopped at %.1f s simulated; received %d, malformed %d, refused (signing) %d",
                 vehicle.time_s, s.received, s.malformed, s.signing_rejected)
    return 0


if __name__ == "__main__":
    sys.exit(main())
