"""Outgoing telemetry: one encoder per MAVLink message type, and per-link stream rates.

Units are converted here and nowhere else in sitl (degE7, mm, cm/s, centidegrees).
The payload (sitl/payload.py) is reported in SERVO_OUTPUT_RAW and RELAY_STATUS, and each
picture as CAMERA_FEEDBACK.
Every timestamp is simulated time since boot. Default rates are 1 Hz for every stream
(as a freshly booted ArduPlane); SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM change them
per link.

Every field is filled within its wire type: integers are rounded and held within the
field's range (NaN goes out as 0), floats within float32's, so no state, however wild,
makes a message that cannot be packed.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.modes import ArduPlaneMode
from sitl import payload_io, px4_mission
from sitl.payload import Payload
from sitl.px4 import Px4Vehicle
from sitl.vehicle import Vehicle

M = mavlink2
_F32_MAX = 3.4028234663852886e38
_I16, _I32 = (-(2**15), 2**15 - 1), (-(2**31), 2**31 - 1)
_U16 = (0, 2**16 - 1)


def _int(value: float, bounds: tuple[int, int]) -> int:
    """``value`` rounded and held within an integer field's ``bounds``; NaN -> 0."""
    if math.isnan(value):
        return 0
    low, high = bounds
    if value <= low or value >= high:
        return low if value <= low else high
    return min(max(round(value), low), high)


def _f32(value: float) -> float:
    """``value`` held within float32's range (NaN stays NaN)."""
    return min(max(value, -_F32_MAX), _F32_MAX) if not math.isnan(value) else value


@dataclass(frozen=True, kw_only=True, slots=True)
class Identity:
    """What the vehicle says it is: MAV_AUTOPILOT, capability bits, versions."""

    autopilot: int
    capabilities: int
    flight_sw_version: int
    uid: int


def identity_for(personality_name: str, sysid: int) -> Identity:
    """The identity the personality ``personality_name`` reports as system ``sysid``."""
    caps = (M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
    if personality_name == "arduplane":
        return Identity(autopilot=M.MAV_AUTOPILOT_ARDUPILOTMEGA, capabilities=caps,
                        flight_sw_version=(4 << 24) | (7 << 16) | (0 << 8) | M.FIRMWARE_VERSION_TYPE_DEV,
                        uid=0x5349544C00000000 | sysid)
    if personality_name == "px4":
        caps |= (M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                 | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                 | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
        return Identity(autopilot=M.MAV_AUTOPILOT_PX4, capabilities=caps,
                        flight_sw_version=(1 << 24) | (16 << 16) | (0 << 8) | M.FIRMWARE_VERSION_TYPE_DEV,
                        uid=0x5349544C00000000 | sysid)
    return Identity(autopilot=M.MAV_AUTOPILOT_GENERIC,
                    capabilities=caps | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
                    flight_sw_version=(0 << 24) | (1 << 16) | M.FIRMWARE_VERSION_TYPE_OFFICIAL,
                    uid=0x5349544C00000000 | sysid)


@dataclass(slots=True)
class LinkStats:
    """Receive counters of one link (or of all links together), and ``unsent``: outgoing
    messages dropped because they could not be built or packed (counted, never fatal)."""

    received: int = 0
    malformed: int = 0
    signing_rejected: int = 0
    unknown: int = 0
    unsent: int = 0


def base_mode(vehicle: Vehicle) -> int:
    """ArduPlane's base_mode flags for the mode (GCS_MAVLink_Plane::base_mode)."""
    flags = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if vehicle.mode != ArduPlaneMode.MANUAL:
        flags |= M.MAV_MODE_FLAG_STABILIZE_ENABLED
    if vehicle.mode not in (ArduPlaneMode.MANUAL, ArduPlaneMode.FBWA):
        flags |= M.MAV_MODE_FLAG_GUIDED_ENABLED
    if vehicle.armed:
        flags |= M.MAV_MODE_FLAG_SAFETY_ARMED
    return flags


class Encoder(payload_io.PayloadMessages):
    """Builds telemetry messages from the vehicle's present state (the payload's: PayloadMessages)."""

    def __init__(self, vehicle: Vehicle, identity: Identity, stats: LinkStats, seed: int | None = None) -> None:
        self.vehicle = vehicle
        self.identity = identity
        self.stats = stats
        self._rng = random.Random(seed)
        self._noise: tuple[int, float, float] = (-1, 0.0, 0.0)
        self.mission_total: Callable[[], int] = lambda: 0
        self._text_id = 0
        self.payload = Payload()

    def _ms(self) -> int:
        return round(self.vehicle.time_s * 1000.0) & 0xFFFFFFFF

    def _us(self) -> int:
        return round(self.vehicle.time_s * 1e6)

    def _latlon_e7(self) -> tuple[int, int]:
        lat, lon = self.vehicle.latlon()
        sigma = self.vehicle.tuning.gps_noise_m
        if sigma > 0.0:
            if self._noise[0] != self.vehicle.steps:
                self._noise = (self.vehicle.steps, self._rng.gauss(0.0, sigma), self._rng.gauss(0.0, sigma))
            lat += math.degrees(self._noise[1] / 6378137.0)
            lon += math.degrees(self._noise[2] / (6378137.0 * max(math.cos(math.radians(lat)), 1e-6)))
        return _int(lat * 1e7, _I32), _int(lon * 1e7, _I32)

    def heartbeat(self):
        """HEARTBEAT: fixed wing, the personality's autopilot, the mode and arming state."""
        v = self.vehicle
        status = M.MAV_STATE_ACTIVE if v.armed else M.MAV_STATE_STANDBY
        custom_mode = v.custom_mode if isinstance(v, Px4Vehicle) else int(v.mode)
        return M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, self.identity.autopilot, base_mode(v),
                                           custom_mode, status, 3)

    def sys_status(self):
        """SYS_STATUS: healthy sensors; the receive error counters in errors_comm / errors_count1..2."""
        sensors = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | M.MAV_SYS_STATUS_SENSOR_GPS
                   | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                   | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL)
        s = self.stats
        health = sensors | M.MAV_SYS_STATUS_GEOFENCE  # no fence, so never breached (as ArduPilot)
        # errors_comm: malformed frames / garbage received; errors_count1: refused for signing.
        return M.MAVLink_sys_status_message(sensors, sensors, health, 100, 12600, 1000, 90, 0,
                                            min(s.malformed, 65535), min(s.signing_rejected, 65535),
                                            min(s.unknown, 65535), 0, 0)

    def gps_raw_int(self):
        """GPS_RAW_INT: a 3D fix at the (noisy) position, AMSL altitude, ground speed and course."""
        v = self.vehicle
        lat, lon = self._latlon_e7()
        speed = v.state.ground_speed_m_s(v.tuning.wind)
        cog = math.degrees(v.state.course_rad(v.tuning.wind)) % 360.0
        return M.MAVLink_gps_raw_int_message(self._us(), M.GPS_FIX_TYPE_3D_FIX, lat, lon,
                                             _int(v.alt_amsl_m * 1000.0, _I32), 121, 200,
                                             _int(speed * 100.0, (0, 65534)), _int(cog * 100.0, _U16) % 36000, 12)

    def global_position_int(self):
        """GLOBAL_POSITION_INT: the (noisy) position, altitudes, velocity and heading."""
        v = self.vehicle
        lat, lon = self._latlon_e7()
        vn, ve = v.ground_velocity()
        hdg = _int(math.degrees(v.state.heading_rad) % 360.0 * 100.0, _U16) % 36000
        return M.MAVLink_global_position_int_message(
            self._ms(), lat, lon, _int(v.alt_amsl_m * 1000.0, _I32), _int(v.state.alt_m * 1000.0, _I32),
            _int(vn * 100.0, _I16), _int(ve * 100.0, _I16), _int(-v.state.climb_rate_m_s * 100.0, _I16), hdg)

    def attitude(self):
        """ATTITUDE: bank, the flight-path pitch, heading and turn rate."""
        v = self.vehicle
        s = v.state
        pitch = math.asin(max(-1.0, min(1.0, s.climb_rate_m_s / max(s.airspeed_m_s, 1.0))))
        return M.MAVLink_attitude_message(self._ms(), _f32(s.bank_rad), pitch, _f32(s.heading_rad), 0.0, 0.0,
                                          _f32(s.turn_rate_rad_s))

    def vfr_hud(self):
        """VFR_HUD: airspeed, ground speed, heading, throttle, altitude and climb."""
        v = self.vehicle
        s = v.state
        heading = _int(math.degrees(s.heading_rad) % 360.0, _I16) % 360
        return M.MAVLink_vfr_hud_message(_f32(s.airspeed_m_s), _f32(s.ground_speed_m_s(v.tuning.wind)), heading,
                                         _int(v.throttle * 100.0, _U16), _f32(v.alt_amsl_m), _f32(s.climb_rate_m_s))

    def home_position(self):
        """HOME_POSITION: home, AMSL."""
        h = self.vehicle.home
        return M.MAVLink_home_position_message(round(h.lat_deg * 1e7), round(h.lon_deg * 1e7),
                                               round(h.alt_m * 1000.0), 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0],
                                               0.0, 0.0, 0.0, self._us())

    def mission_current(self):
        """MISSION_CURRENT: current seq, total, mission state and mode."""
        v = self.vehicle
        if isinstance(v, Px4Vehicle):
            return px4_mission.mission_current(v, self.mission_total())
        total = self.mission_total()
        runner = v.runner
        if total <= 1:
            state = M.MISSION_STATE_NO_MISSION
        elif runner.complete:
            state = M.MISSION_STATE_COMPLETE
        elif v.mode == ArduPlaneMode.AUTO:
            state = M.MISSION_STATE_ACTIVE
        else:
            state = M.MISSION_STATE_PAUSED if runner.started else M.MISSION_STATE_NOT_STARTED
        mode = 1 if v.mode == ArduPlaneMode.AUTO else 2  # mission_mode: 1 in mission mode, 2 suspended
        return M.MAVLink_mission_current_message(runner.current_seq if total > 1 else 0,
                                                 total - 1 if total > 1 else 65535, state, mode)

    def nav_controller_output(self):
        """NAV_CONTROLLER_OUTPUT: the navigation figures and the altitude and airspeed errors."""
        v = self.vehicle
        n = v.nav
        return M.MAVLink_nav_controller_output_message(
            _f32(math.degrees(n.bank_rad)), _f32(math.degrees(n.pitch_rad)),
            _int(math.degrees(n.desired_course_rad), _I16), _int(math.degrees(n.target_bearing_rad), _I16),
            _int(n.target_dist_m, _U16), _f32(v.alt_target_m - v.state.alt_m),
            _f32(v.airspeed_target_m_s - v.state.airspeed_m_s), _f32(n.xtrack_m))

    def autopilot_version(self):
        """AUTOPILOT_VERSION: capabilities, versions and uid."""
        ident = self.identity
        return M.MAVLink_autopilot_version_message(ident.capabilities, ident.flight_sw_version, 0, 0, 0,
                                                   [0] * 8, [0] * 8, [0] * 8, 0x1209, 0x5349, ident.uid)

    def statustext(self, severity: int, text: str):
        """STATUSTEXT of at most 50 ASCII characters."""
        return M.MAVLink_statustext_message(severity, text.encode("ascii", "replace")[:50])

    def statustext_chunks(self, severity: int, text: str) -> list:
        """STATUSTEXT for any length, in MAVLink 2 chunks over 50 characters (as PX4 sends)."""
        self._text_id = self._text_id % 65535 + 1
        return px4_mission.statustext_chunks(severity, text, self._text_id)


STREAMS: dict[int, str] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: "heartbeat",
    M.MAVLINK_MSG_ID_SYS_STATUS: "sys_status",
    M.MAVLINK_MSG_ID_GPS_RAW_INT: "gps_raw_int",
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: "global_position_int",
    M.MAVLINK_MSG_ID_ATTITUDE: "attitude",
    M.MAVLINK_MSG_ID_VFR_HUD: "vfr_hud",
    M.MAVLINK_MSG_ID_HOME_POSITION: "home_position",
    M.MAVLINK_MSG_ID_MISSION_CURRENT: "mission_current",
    M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: "nav_controller_output",
    M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: "servo_output_raw",
    M.MAVLINK_MSG_ID_RELAY_STATUS: "relay_status",
}
"""Messages that stream (message id -> Encoder method)."""

ON_REQUEST: dict[int, str] = {**STREAMS, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: "autopilot_version"}
"""Messages MAV_CMD_REQUEST_MESSAGE can ask for."""

DATA_STREAM_GROUPS: dict[int, tuple[int, ...]] = {
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_GPS_RAW_INT,
                                        M.MAVLINK_MSG_ID_MISSION_CURRENT,
                                        M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT, M.MAVLINK_MSG_ID_RELAY_STATUS),
    M.MAV_DATA_STREAM_RC_CHANNELS: (M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,),
    M.MAV_DATA_STREAM_POSITION: (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,),
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE,),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (M.MAVLINK_MSG_ID_HOME_POSITION,),
}
"""REQUEST_DATA_STREAM groups as ArduPilot maps them (only the messages we have)."""

DEFAULT_INTERVAL_S = 1.0


class StreamSchedule:
    """When each stream is next due on one link, in simulated time."""

    def __init__(self, now_s: float = 0.0) -> None:
        self.interval_s: dict[int, float | None] = {msg_id: DEFAULT_INTERVAL_S for msg_id in STREAMS}
        self._due_s: dict[int, float] = {msg_id: now_s for msg_id in STREAMS}

    def set_interval(self, msg_id: int, interval_s: float | None, now_s: float) -> None:
        """``None`` stops the stream."""
        self.interval_s[msg_id] = interval_s
        self._due_s[msg_id] = now_s

    def due(self, now_s: float) -> list[int]:
        """Streams due at ``now_s`` (each is then rescheduled one interval on)."""
        due = []
        for msg_id, interval in self.interval_s.items():
            if interval is None or now_s + 1e-9 < self._due_s[msg_id]:
                continue
            due.append(msg_id)
            nxt = self._due_s[msg_id] + interval
            self._due_s[msg_id] = nxt if nxt > now_s else now_s + interval
        return due
