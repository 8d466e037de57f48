"""Output profiles: how the law's course-rate command reaches the autopilot (DESIGN.md).

- ``yaw-rate``: SET_POSITION_TARGET_LOCAL_NED, frame 1, yaw rate and z (the generic vehicle);
- ``attitude``: SET_ATTITUDE_TARGET bank angle, mask 0xC6, through ``TurnRateLoop``, with
  altitude by SET_POSITION_TARGET_GLOBAL_INT and speed by MAV_CMD_GUIDED_CHANGE_SPEED
  (ArduPlane, which ignores yaw-rate setpoints);
- ``heading``: MAV_CMD_GUIDED_CHANGE_HEADING with a shaped course and the acceleration limit.
  The law's desired course itself is not sent: ArduPlane holds a course with its own P law
  (bank = GUIDED_P x course error), slow and lightly damped with the roll lag, and a path law's
  course re-sent through it weaves (AUTOPILOTS.md: a zero crossing every ~8.6 s, 3-5 per leg).
  Instead the bank the attitude profile would command (``TurnRateLoop``) is turned into the
  course that makes that P law ask for it: ``present course + bank / GUIDED_P``, plus the
  course the commanded rate turns through in half a command period (the target is held
  until the next one). A GUIDED_P other than the default is learnt from the roll that comes
  back (``HeadingGain``);
- ``course``: SET_POSITION_TARGET_GLOBAL_INT, position only: a point far ahead whose bearing
  makes the autopilot's own bearing tracking turn at the law's course rate (PX4 in OFFBOARD,
  which keeps its own altitude and airspeed control; carrot_mav.app.course_profile).

``resolve_profile`` picks one for ``auto`` from the autopilot's heartbeat and refuses a
profile the autopilot is known not to fly (AUTOPILOTS.md), with the reason (exit 2).

Altitude references travel to the autopilot: the attitude and heading profiles send each
leg's altitude as its item gives it, in SET_POSITION_TARGET_GLOBAL_INT frame 6 (above home),
5 (AMSL) or 11 (above terrain: ArduPlane follows the ground with its terrain data). The
yaw-rate profile's SET_POSITION_TARGET_LOCAL_NED carries a height above the origin, which
holds AMSL altitudes but not terrain ones: ``check_altitude_references`` refuses a mission
with terrain-relative items there (exit 2).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from carrot_mav.app.course_profile import CourseSender
from carrot_mav.core.course_setpoint import CourseSetpointParams
from carrot_mav.core.errors import CarrotMavError
from carrot_mav.core.follower import Sample, StepOutput, TurnRateLoop
from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.leg import AltitudeTarget
from carrot_mav.core.mission import TERRAIN_FRAMES, Mission
from carrot_mav.files.config import Config
from carrot_mav.mavlink import encode
from carrot_mav.mavlink.telemetry import AutopilotKind, VehicleInfo

log = logging.getLogger(__name__)

PROFILES = ("yaw-rate", "attitude", "heading", "course")
_REFRESH_S = 2.0  # altitude and speed targets are re-sent this often (vehicle time)
GUIDED_P_RAD_PER_RAD = math.radians(50.0)
"""ArduPlane's default GUIDED_P: 5000 centidegrees of bank per radian of course error."""
_MAX_HOLD_S = 0.5  # a gap longer than this between samples is not a command period
REFUSED = {
    (AutopilotKind.PX4, "attitude"): "PX4 takes the thrust from SET_ATTITUDE_TARGET: it would leave altitude "
    "and airspeed unheld, and THROTTLE_IGNORE means zero thrust on PX4 (48 m lost in 15 s, AUTOPILOTS.md); "
    "use --output course (the default on PX4)",
    (AutopilotKind.PX4, "yaw-rate"): "PX4 does not enter OFFBOARD on yaw-rate setpoints (it ACKs the mode "
    "change and stays where it was); use --output course",
    (AutopilotKind.PX4, "heading"): "PX4 has no MAV_CMD_GUIDED_CHANGE_HEADING; use --output course",
    (AutopilotKind.ARDUPILOT, "course"): "ArduPlane reads only the altitude of a position setpoint in GUIDED; "
    "use --output attitude (the default on ArduPilot)",
    (AutopilotKind.GENERIC, "course"): "the generic vehicle reads only the altitude of a position setpoint; "
    "use --output yaw-rate (the default)",
}
"""(autopilot, profile) -> why that autopilot cannot be flown with it."""


WIRE_FRAMES = {"home": encode.FRAME_GLOBAL_RELATIVE_ALT_INT, "amsl": encode.FRAME_GLOBAL_INT,
               "terrain": encode.FRAME_GLOBAL_TERRAIN_ALT_INT}
"""Altitude reference -> the SET_POSITION_TARGET_GLOBAL_INT frame that carries it."""


class UnsupportedAutopilot(CarrotMavError):
    """The autopilot cannot be flown by any profile yet (exit 2)."""


class UnsupportedAltitude(CarrotMavError):
    """The mission's altitude references cannot travel in the chosen profile (exit 2)."""


def check_altitude_references(profile: str, mission: Mission) -> None:
    """UnsupportedAltitude when ``profile`` cannot carry an item's altitude reference."""
    if profile != "yaw-rate":
        return
    terrain = [item for item in mission.items[1:] if item.frame in TERRAIN_FRAMES and item.has_position]
    if terrain:
        first = terrain[0]
        raise UnsupportedAltitude(
            f"item {first.seq} {first.name} is {first.alt_m:g} m above terrain (frame {first.frame}), and "
            f"{len(terrain) - 1} more: the yaw-rate profile sends heights above home in "
            "SET_POSITION_TARGET_LOCAL_NED, which has no terrain frame; fly with --output attitude or heading "
            "(SET_POSITION_TARGET_GLOBAL_INT frame 11), or give the items heights above home")


def wire_altitude(alt_m: float, altitude: AltitudeTarget | None) -> tuple[float, int]:
    """(altitude [m], SET_POSITION_TARGET_GLOBAL_INT frame) of a step: its leg's altitude in its
    item's reference, or ``alt_m`` above home when it has none."""
    if altitude is None:
        return alt_m, encode.FRAME_GLOBAL_RELATIVE_ALT_INT
    return altitude.value_m, WIRE_FRAMES[altitude.reference]


def resolve_profile(requested: str, vehicle: VehicleInfo) -> tuple[str, str]:
    """(profile, reason) for ``requested`` (``auto`` or a profile name)."""
    if requested != "auto":
        if requested not in PROFILES:
            raise CarrotMavError(f"unknown output profile {requested!r}")
        why = REFUSED.get((vehicle.autopilot, requested))
        if why is not None:
            raise UnsupportedAutopilot(f"--output {requested} cannot fly a {vehicle.autopilot.value} autopilot: {why}")
        return requested, "asked for with --output"
    if vehicle.autopilot is AutopilotKind.PX4:
        if not vehicle.is_fixed_wing:
            log.warning("PX4 vehicle type %d is not a fixed-wing aircraft", vehicle.mav_type)
        return "course", ("PX4 fixed-wing OFFBOARD flies to position setpoints with its own altitude and airspeed "
                          "control: a point moved along the law's course every step")
    if vehicle.autopilot is AutopilotKind.ARDUPILOT:
        if not vehicle.is_fixed_wing:
            log.warning("ArduPilot vehicle type %d is not a fixed-wing aircraft", vehicle.mav_type)
        return "attitude", "ArduPilot ignores yaw-rate setpoints in GUIDED; it obeys SET_ATTITUDE_TARGET bank"
    return "yaw-rate", f"{vehicle.autopilot.value} autopilot: yaw-rate setpoints are the project's own contract"


class HeadingGain:
    """The autopilot's heading gain relative to the default GUIDED_P [-], learnt in flight: the
    RMS ratio of measured roll to the bank the course offset asks for at the default GUIDED_P
    (lagged by a 0.5 s roll response) over the last ~3 s of turning; banks under 3 degrees or
    near the limit are not used. An amplitude ratio, not a correlation, so a link delay does
    not read as a low gain. Within [0.3, 3]; 1 until a turn has been seen.
    """

    _ROLL_TAU_S = 0.5
    _WINDOW_S = 3.0
    _MIN_BANK_RAD = math.radians(3.0)
    _RANGE = (0.3, 3.0)

    def __init__(self, bank_limit_rad: float) -> None:
        self.ratio = 1.0
        self._max_bank_rad = 0.9 * bank_limit_rad
        self._lagged = 0.0
        self._sums = (0.0, 0.0)  # filtered roll^2, lagged^2
        self._last_s: float | None = None

    def observe(self, time_s: float, offset_rad: float, roll_rad: float | None) -> None:
        """One step: the course offset sent now (target - course) and the roll measured now [rad]."""
        last, self._last_s = self._last_s, time_s
        if roll_rad is None or last is None or not 0.0 < time_s - last <= _MAX_HOLD_S:
            return
        dt = time_s - last
        lagged = self._lagged
        self._lagged += (GUIDED_P_RAD_PER_RAD * offset_rad - lagged) * dt / (self._ROLL_TAU_S + dt)
        if not self._MIN_BANK_RAD <= abs(lagged * self.ratio) <= self._max_bank_rad:
            return
        w = dt / (self._WINDOW_S + dt)
        num, den = self._sums
        self._sums = (num + w * (roll_rad * roll_rad - num), den + w * (lagged * lagged - den))
        low, high = self._RANGE
        self.ratio = min(max(math.sqrt(self._sums[0] / self._sums[1]), low), high)


@dataclass(slots=True)
class SentCommand:
    """What a profile sent for one step (for the flight log)."""

    yaw_rate_rad_s: float
    bank_rad: float | None = None


class ProfileSender:
    """Sends one step's command through a link in one profile."""

    def __init__(self, profile: str, link, *, bank_limit_rad: float, accel_limit_m_s2: float,
                 turn_rate_gain: float, trim_limit: float, origin: GeoPoint | None = None,
                 course: CourseSetpointParams | None = None) -> None:
        if profile not in PROFILES:
            raise CarrotMavError(f"unknown output profile {profile!r}")
        if profile == "course" and origin is None:
            raise CarrotMavError("the course profile needs the local frame's origin")
        self.course = None if origin is None else CourseSender(link, origin, course or CourseSetpointParams())
        self.profile = profile
        self.link = link
        self.accel_limit_m_s2 = accel_limit_m_s2
        self.turn_loop = TurnRateLoop(gain_per_s=turn_rate_gain, trim_limit=trim_limit,
                                      bank_limit_rad=bank_limit_rad)
        self._alt_sent: tuple[tuple[float, int], float] | None = None  # ((alt, frame), vehicle time)
        self._speed_sent: tuple[float | None, float] | None = None
        self._last_sample_s: float | None = None
        self.heading_gain = HeadingGain(bank_limit_rad)
        self._sent = 0

    def send(self, sample: Sample, out: StepOutput) -> SentCommand:
        """Send the command for one follower step in this profile (plus the altitude and speed
        targets when they changed or are due again); returns what was sent, for the log."""
        rate = out.guidance.yaw_rate_rad_s
        if self.profile == "yaw-rate":
            self.link.send_yaw_rate(rate, out.alt_m)
            command = SentCommand(yaw_rate_rad_s=rate)
        elif self.profile == "course":
            assert self.course is not None
            self.course.send(sample, rate, out.alt_m)
            return SentCommand(yaw_rate_rad_s=rate)
        elif self.profile == "attitude":
            bank = self._bank(sample, rate)
            self.link.send_bank(bank, sample.heading_rad)
            self._keep_altitude(sample, out)
            command = SentCommand(yaw_rate_rad_s=rate, bank_rad=bank)
        else:
            bank = self._bank(sample, rate)
            self.link.change_heading(self._course_for(sample, bank, rate), self.accel_limit_m_s2)
            self._keep_altitude(sample, out)
            command = SentCommand(yaw_rate_rad_s=rate, bank_rad=bank)
        self._keep_speed(sample, out)
        self._sent += 1
        return command

    @property
    def sent(self) -> int:
        """Setpoints sent so far (the course profile's keep-alive repeats included)."""
        return self._sent + (self.course.sent if self.course is not None else 0)

    def hold(self, sample: Sample) -> None:
        """``course``: stream the hold-course point PX4 needs before OFFBOARD (else nothing)."""
        if self.profile == "course" and self.course is not None:
            self.course.hold(sample)

    def keep_alive(self) -> bool:
        """``course``: the last point again if the stream would fall under 10 Hz; True if sent."""
        return self.profile == "course" and self.course is not None and self.course.keep_alive()

    def _bank(self, sample: Sample, rate_rad_s: float) -> float:
        """The bank [rad] that gives the course rate, from the turn-rate loop fed this sample."""
        self.turn_loop.observe(sample.time_s, sample.heading_rad, roll_rad=sample.roll_rad,
                               airspeed_m_s=sample.airspeed_m_s)
        return self.turn_loop.bank_for(rate_rad_s, sample.airspeed_or_ground_m_s)

    def _course_for(self, sample: Sample, bank_rad: float, rate_rad_s: float) -> float:
        """``heading`` profile: the course [rad] whose error makes ArduPlane's heading P law
        bank ``bank_rad`` (with its learnt gain), led by half a command period of the turn."""
        last, self._last_sample_s = self._last_sample_s, sample.time_s
        period = 0.0 if last is None else min(max(sample.time_s - last, 0.0), _MAX_HOLD_S)
        offset = bank_rad / (GUIDED_P_RAD_PER_RAD * self.heading_gain.ratio) + 0.5 * period * rate_rad_s
        self.heading_gain.observe(sample.time_s, offset, sample.roll_rad)
        return sample.course_rad + offset

    def forget(self) -> None:
        """Send the altitude and speed targets again with the next step (the vehicle restarted)."""
        self._alt_sent = None
        self._speed_sent = None

    def _keep_altitude(self, sample: Sample, out: StepOutput) -> None:
        alt_m, frame = wire_altitude(out.alt_m, getattr(out, "altitude", None))  # None: a bare step, above home
        last = self._alt_sent
        if last is None or last[0] != (alt_m, frame) or sample.time_s - last[1] >= _REFRESH_S:
            if frame == encode.FRAME_GLOBAL_RELATIVE_ALT_INT:  # the link's own default: above home
                self.link.send_altitude(alt_m)
            else:
                self.link.send_altitude(alt_m, frame=frame)
            self._alt_sent = ((alt_m, frame), sample.time_s)

    def _keep_speed(self, sample: Sample, out: StepOutput) -> None:
        if out.speed_m_s is None:
            return
        last = self._speed_sent
        if last is None or last[0] != out.speed_m_s or sample.time_s - last[1] >= 5 * _REFRESH_S:
            self.link.change_speed(out.speed_m_s)
            self._speed_sent = (out.speed_m_s, sample.time_s)


def sender_for(profile: str, link, config: Config, origin: GeoPoint) -> ProfileSender:
    """The companion's sender in ``profile``, its limits and gains from ``config`` (gains, companion)."""
    gains, companion = config.gains, config.companion
    course = CourseSetpointParams(time_constant_s=companion.course_time_constant_s,
                                  trim_gain_per_s=companion.turn_rate_gain, trim_limit=companion.turn_trim_limit)
    return ProfileSender(profile, link, bank_limit_rad=gains.bank_limit_rad, accel_limit_m_s2=gains.accel_limit_m_s2,
                         turn_rate_gain=companion.turn_rate_gain, trim_limit=companion.turn_trim_limit,
                         origin=origin, course=course)
