"""The telemetry the companion believes: the link's latest values passed through the core's
plausibility gate (carrot_mav.core.plausibility), and the follower's sample built from them.

``TrustedTelemetry.update(link)`` feeds the gate every value that is new in the link's
``latest`` (each decoded message is a new object, so values read while the link waited
for an answer are judged too; the companion calls it after every message it reads, so
each sample of a burst is judged, though it steps only on the newest). The loop steps only
on an accepted position that is fresh by the vehicle's own clock (``update`` says so) and
keeps its staleness on the wall time of the last such one (``position_age_s``); refused values are counted
by kind (``rejected``) and never reach the law: a refused airspeed or attitude is treated
as missing, a refused home as no home.
"""

from __future__ import annotations

import logging
from typing import Any

from carrot_mav.core.follower import Sample
from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.mission import Mission
from carrot_mav.core.plausibility import PlausibilityLimits, PositionVerdict, TelemetryGate

log = logging.getLogger(__name__)

AIRSPEED_STALE_S = 5.0
"""VFR_HUD streams at 1 Hz by default and airspeed changes slowly: older than this is unused [s]."""


class TrustedTelemetry:
    """The gate over one link's telemetry (see the module docstring)."""

    def __init__(self, limits: PlausibilityLimits, *, stale_s: float) -> None:
        self.gate = TelemetryGate(limits)
        self.stale_s = stale_s
        self.fresh_wall_s: float | None = None
        """Wall time [s] of the last accepted position that was fresh by the vehicle's clock."""
        self.newest_fresh = False
        """The newest position judged was accepted and fresh: the loop may step on it."""
        self.position: Any = None
        """The last accepted GLOBAL_POSITION_INT value (None: none yet)."""
        self.verdict: PositionVerdict | None = None
        """The gate's answer for the newest position judged."""
        self._seen: dict[str, Any] = {}
        self._attitude: tuple[Any, float] | None = None
        self._airspeed: tuple[float, float] | None = None

    @property
    def rejected(self) -> dict[str, int]:
        """Refused values by kind."""
        return dict(sorted(self.gate.rejected.items()))

    def _new(self, link, kind: str) -> Any:
        value = link.latest.get(kind)
        if value is None or value is self._seen.get(kind):
            return None
        self._seen[kind] = value
        return value

    def update(self, link) -> bool:
        """Judge what is new in ``link.latest``; True when a new position was accepted and is
        fresh: no later than ``stale_s`` by the vehicle's clock (not one that sat in a buffer)."""
        now = link.now()
        att = self._new(link, "ATTITUDE")
        if att is not None and self.gate.attitude(att):
            self._attitude = (att, now)
        hud = self._new(link, "VFR_HUD")
        if hud is not None and self.gate.airspeed(hud.airspeed_m_s):
            self._airspeed = (hud.airspeed_m_s, now)
        pos = self._new(link, "GLOBAL_POSITION_INT")
        if pos is None:
            return False
        self.verdict = self.gate.position(pos, now)
        self.newest_fresh = False
        if not self.verdict.accepted:
            return False
        self.position = pos
        if self.verdict.lag_s > self.stale_s:
            log.debug("a position %.2f s late by the vehicle's clock: not acted on", self.verdict.lag_s)
            return False
        self.fresh_wall_s = now
        self.newest_fresh = True
        return True

    def position_age_s(self, now_s: float) -> float:
        """Wall seconds since the last accepted, fresh position (inf if none)."""
        return float("inf") if self.fresh_wall_s is None else now_s - self.fresh_wall_s

    def home(self, link, timeout_s: float = 3.0) -> GeoPoint | None:
        """The vehicle's home if it reports one that is set (0, 0 is "not set")."""
        home = link.read_home(timeout_s=timeout_s)
        if home is not None and not self.gate.home(home):
            log.warning("the vehicle's home %.7f, %.7f is not set (or not possible): not used",
                        home.lat_deg, home.lon_deg)
            return None
        return home

    def sample(self, origin: GeoPoint, now_s: float, stale_s: float) -> Sample:
        """The follower's input from the accepted telemetry: position and course from the last
        accepted position (its time on the gate's continuous clock), heading and roll from an
        accepted ATTITUDE fresher than ``stale_s``, airspeed from an accepted, fresh VFR_HUD."""
        pos, verdict = self.position, self.verdict
        assert pos is not None and verdict is not None
        north, east = geodetic_to_ne(pos.lat_deg, pos.lon_deg, origin)
        att = self._attitude[0] if self._attitude and now_s - self._attitude[1] <= stale_s else None
        heading = att.yaw_rad if att else (pos.heading_rad if pos.heading_rad is not None else pos.course_rad)
        air = self._airspeed
        airspeed = air[0] if air and air[0] > 1.0 and now_s - air[1] <= AIRSPEED_STALE_S else None
        return Sample(time_s=verdict.time_s, position=PointNE(north_m=float(north), east_m=float(east)),
                      alt_m=pos.rel_alt_m, course_rad=pos.course_rad, ground_speed_m_s=pos.ground_speed_m_s,
                      heading_rad=heading, airspeed_m_s=airspeed, roll_rad=att.roll_rad if att else None)


def trusted_origin(link, mission: Mission, trusted: TrustedTelemetry) -> GeoPoint:
    """The local frame's origin: the vehicle's home when it is set, else the mission's home
    (item 0), else the last accepted position. The gate believes positions at 0, 0 only
    when this origin is near there."""
    home = trusted.home(link)
    if home is not None:
        log.info("origin: the vehicle's home")
    elif (item0 := mission.home) is not None and item0.has_position:
        home = GeoPoint(lat_deg=item0.lat_deg, lon_deg=item0.lon_deg, alt_m=item0.alt_m)
        log.info("origin: the mission's home (the vehicle reported none)")
    else:
        pos = trusted.position
        home = GeoPoint(lat_deg=pos.lat_deg, lon_deg=pos.lon_deg, alt_m=pos.alt_amsl_m - pos.rel_alt_m)
        log.info("origin: where the vehicle is now (no home known)")
    log.info("origin %.7f, %.7f, %.1f m AMSL", home.lat_deg, home.lon_deg, home.alt_m)
    trusted.gate.set_home(home)
    return home
