"""What differs between the fake vehicle's personalities, in one place.

``generic`` is the project's own contract (DESIGN.md): it obeys yaw-rate
``SET_POSITION_TARGET_LOCAL_NED`` setpoints and turns at the ideal coordinated rate.
``arduplane`` behaves as a real ArduPlane was measured to behave (AUTOPILOTS.md): it
ignores yaw-rate setpoints (frame 7 only moves the altitude target), turns at about
74 % of g tan(bank) / V, caps telemetry at 40 Hz, asks for mission items with the
legacy MISSION_REQUEST, keeps its own home as mission item 0, stores commands without a
location without their frame (read back in frame 0), refuses MISSION_CLEAR_ALL while AUTO
is flying the mission (AP_Mission::clear), and holds GUIDED_CHANGE_HEADING with ArduPlane's
own heading controller (the ``GUIDED_P`` PID, ModeGuided::update). ``px4``
behaves as a measured PX4 fixed-wing (AUTOPILOTS.md): PX4's modes and parameters, OFFBOARD
instead of GUIDED (sitl/px4.py), mission item 0 = the first mission item (no home item) and
AUTO flown with an NPFG-like follower.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.modes import ArduPlaneMode


@dataclass(frozen=True, kw_only=True, slots=True)
class Personality:
    """name: "generic" or "arduplane"
    turn_efficiency: achieved / ideal coordinated turn rate at a held bank [-], (0, 1]
    max_stream_hz: highest rate SET_MESSAGE_INTERVAL grants [Hz]
    obeys_yaw_rate: SET_POSITION_TARGET_LOCAL_NED yaw rate (frame 1) turns the aircraft
    legacy_mission_requests: upload asks with MISSION_REQUEST instead of MISSION_REQUEST_INT
    home_is_item0: mission item 0 is the vehicle's home (uploaded item 0 is discarded)
    frameless_commands: commands ArduPilot stores without a location lose their frame
        (read back in frame 0, AUTOPILOTS.md); the _INT frames are stored as their twins
    mode_at_mission_end: the mode (ArduPlane's numbers, as the vehicle's behaviours) AUTO
        changes to after the last item, airborne: RTL (11) as ArduPlane does ("Mission
        complete"), LOITER (12) where it is, at the last point, as PX4 does ("Mission
        finished, loitering": AUTO.LOITER); None: it orbits the last point in AUTO
    auto_law: the law AUTO flies the stored mission with: "l1" as ArduPlane's own
        navigation (L1 with its waypoint switching), "npfg" as PX4's, "carrot" for the
        generic vehicle
    wp_radius_m: default waypoint acceptance radius [m] (ArduPlane's WP_RADIUS is 90 m: L1
        turns min(90 m, L1) early; PX4's NAV_ACC_RAD 10 m)
    clear_refused_while_running: MISSION_CLEAR_ALL is answered MAV_MISSION_ERROR while AUTO
        flies the mission (ArduPilot); otherwise it is accepted and AUTO stops and loiters
    heading_gain: GUIDED_CHANGE_HEADING bank per course error [rad/rad]
    heading_knows_efficiency: the heading hold asks for the bank that gives param3's lateral
        acceleration with the airframe's turn efficiency (the generic vehicle); ArduPlane
        limits the bank to atan(param3 / g) and turns at whatever rate that bank gives
    first_item_seq: wire seq of the first mission item: 1 when item 0 is home (ArduPilot,
        generic), 0 on PX4, whose missions have no home item
    """

    name: str
    turn_efficiency: float
    max_stream_hz: float
    obeys_yaw_rate: bool
    legacy_mission_requests: bool
    home_is_item0: bool
    frameless_commands: bool = False
    mode_at_mission_end: int | None = None
    auto_law: str = "carrot"
    wp_radius_m: float = 30.0
    clear_refused_while_running: bool = False
    heading_gain: float = 1.0
    heading_knows_efficiency: bool = True
    first_item_seq: int = 1

    @property
    def is_arduplane(self) -> bool:
        """This is the ``arduplane`` personality."""
        return self.name == "arduplane"

    @property
    def is_px4(self) -> bool:
        """True for the ``px4`` personality."""
        return self.name == "px4"

    def mission_end_text(self, *, landed: bool) -> str:
        """What AUTO says after the last item: PX4's navigator "Mission finished, landed" /
        "..., loitering" (mission_base.cpp), ArduPilot's "Mission complete"."""
        if self.is_px4:
            return "Mission finished, landed" if landed else "Mission finished, loitering"
        return "Mission complete"


ARDUPLANE_GUIDED_P = math.radians(50.0)
"""ArduPlane's default GUIDED_P, 5000 centidegrees of bank per radian of course error, as
[rad/rad] (ParametersG2::guidedHeading: I, D and FF 0, 5 Hz filters)."""

GENERIC = Personality(
    name="generic",
    turn_efficiency=1.0,
    max_stream_hz=50.0,
    obeys_yaw_rate=True,
    legacy_mission_requests=False,
    home_is_item0=False,
)

ARDUPLANE = Personality(
    name="arduplane",
    turn_efficiency=0.74,
    max_stream_hz=40.0,
    obeys_yaw_rate=False,
    legacy_mission_requests=True,
    home_is_item0=True,
    frameless_commands=True,
    mode_at_mission_end=ArduPlaneMode.RTL,
    auto_law="l1",
    wp_radius_m=90.0,
    clear_refused_while_running=True,
    heading_gain=ARDUPLANE_GUIDED_P,
    heading_knows_efficiency=False,
)

PX4 = Personality(
    name="px4",
    turn_efficiency=1.0,
    max_stream_hz=50.0,
    obeys_yaw_rate=False,
    legacy_mission_requests=False,
    home_is_item0=False,
    auto_law="npfg",
    wp_radius_m=10.0,
    first_item_seq=0,
    mode_at_mission_end=ArduPlaneMode.LOITER,  # reported as AUTO.LOITER
)

PERSONALITIES = {p.name: p for p in (GENERIC, ARDUPLANE, PX4)}


def personality(name: str) -> Personality:
    """The personality called ``name``; ValueError for an unknown one."""
    try:
        return PERSONALITIES[name]
    except KeyError:
        raise ValueError(f"unknown personality {name!r} (choose from {', '.join(PERSONALITIES)})") from None
