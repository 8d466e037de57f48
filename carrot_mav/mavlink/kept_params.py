"""What ArduPlane keeps of each mission command's seven params, and how.

ArduPilot does not store a MISSION_ITEM_INT: it packs each command into 15 bytes
(AP_Mission::mavlink_int_to_mission_cmd) and unpacks it for a download
(AP_Mission::mission_cmd_to_mavlink_int), which starts from a zeroed item. So a read-back
returns 0 for every param the command does not use, whole numbers where the field is an
integer, and only a direction where only a direction is kept. ``KEPT`` writes that down per
command, one letter per param (1-4, then x, y, z):

- ``v`` a value kept as a float; ``w`` kept as a whole number (truncated toward zero);
- ``b`` a whole number from 0 to 255 (ArduPlane's waypoint acceptance and pass-by radii,
  a loiter's turns); ``r`` a loiter-turns radius: whole metres up to 255 m, then tens of
  metres; ``s`` only the sign (read back as -1 or 1); ``f`` only whether it is > 0 (1 or 0);
- ``-`` not kept (read back as 0);
- ``L`` the location (latitude, longitude, altitude): kept, the altitude in whole
  centimetres (truncated toward zero).

Taken from the ArduPlane build of AP_Mission (ArduPilot 4.x); a command not in ``KEPT``
is taken as kept whole. Pure: no I/O.
"""

from __future__ import annotations

import math
from dataclasses import replace

from carrot_mav.core.mission import MissionItem

KEPT: dict[int, str] = {
    16: "-bb-LLL",    # NAV_WAYPOINT: acceptance radius, pass-by (hold time and yaw: not on a plane)
    17: "--w-LLL",    # NAV_LOITER_UNLIM: signed radius
    18: "b-rfLLL",    # NAV_LOITER_TURNS: turns, signed radius, exit from the tangent
    19: "w-sfLLL",    # NAV_LOITER_TIME: time; the radius is not kept, only its direction
    20: "-------",    # NAV_RETURN_TO_LAUNCH
    21: "w--sLLL",    # NAV_LAND: abort altitude, yaw direction
    22: "w---LLL",    # NAV_TAKEOFF: minimum pitch
    30: "w---LLL",    # NAV_CONTINUE_AND_CHANGE_ALT: climb or descend
    31: "-w-fLLL",    # NAV_LOITER_TO_ALT: signed radius, exit from the tangent
    83: "vvw----",    # NAV_ALTITUDE_WAIT
    84: "----LLL",    # NAV_VTOL_TAKEOFF
    85: "w---LLL",    # NAV_VTOL_LAND: options
    92: "w---LLL",    # NAV_GUIDED_ENABLE
    93: "vwww---",    # NAV_DELAY: seconds, hour, minute, second
    112: "v------",   # CONDITION_DELAY
    114: "v------",   # CONDITION_DISTANCE
    115: "vvww---",   # CONDITION_YAW: angle, rate, direction, relative
    176: "w------",   # DO_SET_MODE
    177: "ww-----",   # DO_JUMP: target item, repeats
    178: "wvv----",   # DO_CHANGE_SPEED: speed type, speed, throttle
    179: "w---LLL",   # DO_SET_HOME: use current
    181: "ww-----",   # DO_SET_RELAY: relay, state
    182: "wwv----",   # DO_REPEAT_RELAY: relay, count, cycle time
    183: "ww-----",   # DO_SET_SERVO: channel, PWM
    184: "wwwv---",   # DO_REPEAT_SERVO: channel, PWM, count, cycle time
    189: "----LLL",   # DO_LAND_START
    191: "----LLL",   # DO_GO_AROUND
    194: "w------",   # DO_SET_REVERSE
    195: "----LLL",   # DO_SET_ROI_LOCATION
    197: "-------",   # DO_SET_ROI_NONE
    201: "w---LLL",   # DO_SET_ROI: ROI mode
    202: "wwwwwwv",   # DO_DIGICAM_CONFIGURE (x, y, z are settings, not a place)
    203: "wwwwww-",   # DO_DIGICAM_CONTROL: session, zoom, step, focus, shoot, command id
    205: "vvv----",   # DO_MOUNT_CONTROL: pitch, roll, yaw
    206: "v-w----",   # DO_SET_CAM_TRIGG_DIST: distance, trigger once now
    207: "w------",   # DO_FENCE_ENABLE
    208: "w------",   # DO_PARACHUTE
    210: "w------",   # DO_INVERTED_FLIGHT
    211: "ww-----",   # DO_GRIPPER: gripper, action
    212: "w------",   # DO_AUTOTUNE_ENABLE
    215: "w------",   # DO_SET_RESUME_REPEAT_DIST
    216: "w------",   # DO_SPRAYER
    218: "ww-----",   # DO_AUX_FUNCTION: function, switch position
    222: "wvvv---",   # DO_GUIDED_LIMITS
    531: "wv-----",   # SET_CAMERA_ZOOM: type, value
    532: "wv-----",   # SET_CAMERA_FOCUS: type, value
    600: "w------",   # JUMP_TAG: tag
    601: "ww-----",   # DO_JUMP_TAG: tag, repeats
    2000: "wvww---",  # IMAGE_START_CAPTURE: camera, interval, count, first sequence number
    2001: "w------",  # IMAGE_STOP_CAPTURE: camera
    2500: "w------",  # VIDEO_START_CAPTURE: stream
    2501: "w------",  # VIDEO_STOP_CAPTURE: stream
    3000: "w------",  # DO_VTOL_TRANSITION: target state
}
"""Per command, how each of params 1-4, x, y, z is kept (module docstring)."""

ALL_KEPT = "vvvvvvv"
"""A command ArduPlane does not list: taken as kept whole."""


def kept(command: int) -> str:
    """The seven letters of ``command`` (``ALL_KEPT`` for a command not in ``KEPT``)."""
    return KEPT.get(int(command), ALL_KEPT)


def is_stored_with_location(command: int) -> bool:
    """True when ArduPlane keeps a location (x, y, z and the altitude's frame) for ``command``."""
    return kept(command).endswith("LLL")


def _loiter_turns_radius(value: float) -> float:
    size = abs(value)
    whole = math.trunc(size) if size <= 255 else min(255, math.trunc(size * 0.1)) * 10
    return float(-whole if value < 0 else whole)


def stored_value(letter: str, value: float) -> float:
    """``value`` as ArduPlane gives back a param kept as ``letter`` (a kept NaN stays NaN)."""
    if letter == "-":
        return 0.0
    if letter == "s":
        return -1.0 if value < 0 else 1.0  # NaN: no direction given, read back as 1
    if letter == "f":
        return 1.0 if value > 0 else 0.0
    if math.isnan(value) or letter in "vL":
        return value
    if letter == "r":
        return _loiter_turns_radius(value)
    whole = float(math.trunc(value))
    return min(255.0, max(0.0, whole)) if letter == "b" else whole


def centimetres(alt_m: float) -> float:
    """An altitude as ArduPilot keeps a location's: whole centimetres, truncated toward zero."""
    return alt_m if not math.isfinite(alt_m) else math.trunc(alt_m * 100.0) / 100.0


def ardupilot_read_back(item: MissionItem) -> MissionItem:
    """``item`` as ArduPlane gives it back: only the kept params, as they are kept (zeros
    elsewhere); a location's altitude in whole centimetres; autocontinue 1 (it is not
    stored). The frame is the caller's."""
    letters = kept(item.command)
    p1, p2, p3, p4, x, y, z = (stored_value(letter, value) for letter, value in
                               zip(letters, (*item.params, item.lat_deg, item.lon_deg, item.alt_m)))
    if letters[6] == "L":
        z = centimetres(item.alt_m)
    return replace(item, param1=p1, param2=p2, param3=p3, param4=p4, lat_deg=x, lon_deg=y, alt_m=z,
                   autocontinue=True)


LOITER_RADIUS_DEFAULT_M = 60.0
"""The radius ArduPlane loiters at when WP_LOITER_RAD is itself within 1 m of 0 (its
config.h LOITER_RADIUS_DEFAULT) [m]."""
_RADIUS_PARAM = {17: 3, 18: 3, 19: 3, 31: 2}  # loiter command -> the param (1-4) holding its radius


def uses_default_radius(item: MissionItem) -> bool:
    """True when ArduPlane flies the stored loiter ``item`` at its default radius (from
    WP_LOITER_RAD): a LOITER_TIME (it keeps no radius), or a stored radius of 1 m or less
    (or NaN). False for a command that is no loiter."""
    number = _RADIUS_PARAM.get(int(item.command))
    return number is not None and (item.command == 19 or not abs(item.params[number - 1]) > 1.0)


def flown_loiter_radius(item: MissionItem, wp_loiter_rad_m: float) -> float | None:
    """The signed radius [m] (negative = counter-clockwise) ArduPlane's AUTO flies a stored
    loiter item at, given the vehicle's WP_LOITER_RAD; None for a command that is no loiter.

    As Plane::update_loiter: at the default radius (``uses_default_radius``) it flies
    |WP_LOITER_RAD| (``LOITER_RADIUS_DEFAULT_M`` when that is within 1 m of 0),
    counter-clockwise when the item says so, else in WP_LOITER_RAD's direction; otherwise
    the stored radius in the item's direction. ``item`` is in its stored form
    (``ardupilot_read_back``)."""
    number = _RADIUS_PARAM.get(int(item.command))
    if number is None:
        return None
    stored = item.params[number - 1]
    counter = stored < 0.0  # NaN: no direction given (ArduPilot stores it clockwise)
    if not uses_default_radius(item):
        return -abs(stored) if counter else abs(stored)
    radius = abs(wp_loiter_rad_m) if abs(wp_loiter_rad_m) > 1.0 else LOITER_RADIUS_DEFAULT_M
    return -radius if counter or wp_loiter_rad_m < 0.0 else radius


def as_flown(item: MissionItem, wp_loiter_rad_m: float) -> MissionItem:
    """The stored ``item`` with its loiter radius as ArduPlane flies it (``flown_loiter_radius``),
    so that a planner reading the radius param flies what the vehicle would; other items as they are."""
    radius = flown_loiter_radius(item, wp_loiter_rad_m)
    if radius is None:
        return item
    return replace(item, param2=radius) if _RADIUS_PARAM[int(item.command)] == 2 else replace(item, param3=radius)
