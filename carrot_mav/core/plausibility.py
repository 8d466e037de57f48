"""The plausibility gate: telemetry the law may use, and what it refused, by kind.

Every value the law reads passes here first; a value that cannot be true of the airframe
is refused and counted (``rejected``: kind -> count), and the caller treats the field as
missing. Kinds:

- ``position_range``: latitude or longitude off the globe, or exactly 0, 0 ("not set")
  unless home really is near 0, 0 (``set_home``);
- ``position_jump``: the distance from the last accepted position, over the vehicle's
  time between the two (``time_boot_ms``), implies more than ``max_speed_m_s`` (plus
  ``position_slack_m`` for the position's own noise);
- ``velocity``: a reported ground velocity over ``max_speed_m_s`` or a vertical one over
  ``max_climb_m_s``;
- ``time_jump``: a boot time further ahead than the vehicle could have counted
  (``carrot_mav.core.vehicle_clock``); a jump is never a restart;
- ``airspeed``: outside [0, ``max_speed_m_s``] (a VFR_HUD airspeed of 3e38);
- ``attitude``: roll or yaw outside [-pi, pi], pitch outside [-pi/2, pi/2], a body rate
  over ``max_body_rate_rad_s``;
- ``home``: a home at 0, 0 (the usual "not set") or off the globe.

A position is accepted once two in a row agree with each other (one wild first sample is
not taken as the anchor), and from then on against the last accepted one, so one wild
sample in the middle of a flight moves nothing. Duplicate and reordered positions
(``Tick.OLD``) are neither accepted nor counted. Pure: values and wall times come in as
arguments; duck-typed values (any object with the fields named) keep it free of the
MAVLink layer.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Protocol

from carrot_mav.core.geo import GeoPoint, geodetic_to_ecef
from carrot_mav.core.vehicle_clock import ClockLimits, Tick, VehicleClock

NULL_ISLAND_DEG = 1e-6
"""A latitude and longitude both within this of 0 [deg] is the "not set" position."""
HOME_NEAR_NULL_M = 50_000.0
"""Positions at 0, 0 are believed when home is within this of it [m]."""


@dataclass(frozen=True, kw_only=True, slots=True)
class PlausibilityLimits:
    """What the airframe can do (the companion builds it from the ``plausibility`` config section).

    max_speed_m_s: the largest ground speed (implied or reported) and airspeed [m/s], > 0
    max_climb_m_s: the largest vertical speed [m/s], > 0
    position_slack_m: position noise allowed on top of max speed x time [m], >= 0
    max_body_rate_rad_s: the largest body rate in ATTITUDE [rad/s], > 0
    clock: how far the vehicle's clock may move (``carrot_mav.core.vehicle_clock``)
    """

    max_speed_m_s: float
    max_climb_m_s: float = 60.0
    position_slack_m: float = 30.0
    max_body_rate_rad_s: float = 20.0
    clock: ClockLimits = ClockLimits()

    def __post_init__(self) -> None:
        if not (self.max_speed_m_s > 0.0 and self.max_climb_m_s > 0.0 and self.position_slack_m >= 0.0
                and self.max_body_rate_rad_s > 0.0):
            raise ValueError("max_speed_m_s, max_climb_m_s, max_body_rate_rad_s > 0, position_slack_m >= 0")


class PositionLike(Protocol):
    """A position sample: degrees, NED velocity [m/s], the vehicle's boot time [s]."""

    lat_deg: float
    lon_deg: float
    vn_m_s: float
    ve_m_s: float
    vd_m_s: float
    time_boot_s: float


class AttitudeLike(Protocol):
    """An attitude sample [rad], [rad/s]."""

    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    rollspeed_rad_s: float
    pitchspeed_rad_s: float
    yawspeed_rad_s: float


@dataclass(frozen=True, kw_only=True, slots=True)
class PositionVerdict:
    """The gate's answer for one position sample.

    accepted: the law may use it; kind: why not (a ``rejected`` key; ``unconfirmed`` for a
    first position still waiting for a second that agrees), None when accepted or merely
    old or pending (see ``tick``); tick: what its boot time was; time_s: its time on a clock that never
    restarts or jumps [s]; lag_s: how late it is by the vehicle's clock [s].
    """

    accepted: bool
    kind: str | None
    tick: Tick
    time_s: float
    lag_s: float


def _chord_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    x1, y1, z1 = geodetic_to_ecef(lat1, lon1, 0.0)
    x2, y2, z2 = geodetic_to_ecef(lat2, lon2, 0.0)
    return float(math.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2 + (z1 - z2) ** 2))


def _on_globe(lat_deg: float, lon_deg: float) -> bool:
    return math.isfinite(lat_deg) and math.isfinite(lon_deg) and -90.0 <= lat_deg <= 90.0 \
        and -180.0 <= lon_deg <= 180.0


def _null_island(lat_deg: float, lon_deg: float) -> bool:
    return abs(lat_deg) < NULL_ISLAND_DEG and abs(lon_deg) < NULL_ISLAND_DEG


class TelemetryGate:
    """Accepts or refuses telemetry values one by one (see the module docstring)."""

    def __init__(self, limits: PlausibilityLimits) -> None:
        self.limits = limits
        self.clock = VehicleClock(limits.clock)
        self.rejected: Counter[str] = Counter()
        self.accepted_wall_s: float | None = None
        """Wall time [s] of the last accepted position (None: none yet)."""
        self._anchor: PositionLike | None = None
        self._candidate: PositionLike | None = None
        self._home_near_null = False

    def set_home(self, home: GeoPoint) -> None:
        """The flight's home: positions at 0, 0 are believed when it is near there."""
        self._home_near_null = _chord_m(home.lat_deg, home.lon_deg, 0.0, 0.0) <= HOME_NEAR_NULL_M

    def restart(self) -> None:
        """The vehicle restarted: forget the accepted position (its clock starts again)."""
        self._anchor = self._candidate = None

    def _refuse(self, kind: str) -> str:
        self.rejected[kind] += 1
        return kind

    def position(self, pos: PositionLike, wall_s: float) -> PositionVerdict:
        """Judge one position sample read at ``wall_s`` [s]."""
        kind = self._static_position_fault(pos)
        tick = Tick.OLD
        if kind is None:
            tick = self.clock.observe(pos.time_boot_s, wall_s)
            if tick is Tick.RESTART:
                self.restart()
            if tick is Tick.JUMP:
                kind = self._refuse("time_jump")
            elif tick in (Tick.NEW, Tick.RESTART):
                kind = self._against_anchor(pos)
        accepted = kind is None and tick in (Tick.NEW, Tick.RESTART)
        if accepted:
            self.accepted_wall_s = wall_s
        return PositionVerdict(accepted=accepted, kind=kind, tick=tick,
                               time_s=self.clock.continuous_s(pos.time_boot_s),
                               lag_s=self.clock.lag_s(pos.time_boot_s, wall_s))

    def _static_position_fault(self, pos: PositionLike) -> str | None:
        if not _on_globe(pos.lat_deg, pos.lon_deg) or (_null_island(pos.lat_deg, pos.lon_deg)
                                                       and not self._home_near_null):
            return self._refuse("position_range")
        vel = (pos.vn_m_s, pos.ve_m_s, pos.vd_m_s, pos.time_boot_s)
        if not all(math.isfinite(v) for v in vel) or math.hypot(pos.vn_m_s, pos.ve_m_s) > self.limits.max_speed_m_s \
                or abs(pos.vd_m_s) > self.limits.max_climb_m_s:
            return self._refuse("velocity")
        return None

    def _reachable(self, a: PositionLike, b: PositionLike) -> bool:
        dt = abs(b.time_boot_s - a.time_boot_s)
        allowed = self.limits.max_speed_m_s * dt + self.limits.position_slack_m
        return _chord_m(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg) <= allowed

    def _against_anchor(self, pos: PositionLike) -> str | None:
        """None when ``pos`` becomes the accepted position; else why not."""
        if self._anchor is not None:
            if not self._reachable(self._anchor, pos):
                return self._refuse("position_jump")
            self._anchor = pos
            return None
        candidate, self._candidate = self._candidate, pos
        if candidate is not None and self._reachable(candidate, pos):
            self._anchor, self._candidate = pos, None
            return None
        if candidate is not None:
            self._refuse("position_jump")
        return "unconfirmed"

    def airspeed(self, airspeed_m_s: float) -> bool:
        """True when an airspeed [m/s] can be true; a refused one is counted."""
        if math.isfinite(airspeed_m_s) and 0.0 <= airspeed_m_s <= self.limits.max_speed_m_s:
            return True
        self._refuse("airspeed")
        return False

    def attitude(self, att: AttitudeLike) -> bool:
        """True when an attitude can be true; a refused one is counted."""
        angles_ok = abs(att.roll_rad) <= math.pi and abs(att.pitch_rad) <= 0.5 * math.pi \
            and abs(att.yaw_rad) <= math.pi + 1e-6
        limit = self.limits.max_body_rate_rad_s
        rates = (att.rollspeed_rad_s, att.pitchspeed_rad_s, att.yawspeed_rad_s)
        if angles_ok and all(abs(r) <= limit for r in rates):
            return True
        self._refuse("attitude")
        return False

    def home(self, home: GeoPoint) -> bool:
        """True when a reported home is set and on the globe; a refused one is counted."""
        if _on_globe(home.lat_deg, home.lon_deg) and not _null_island(home.lat_deg, home.lon_deg) \
                and math.isfinite(home.alt_m):
            return True
        self._refuse("home")
        return False
