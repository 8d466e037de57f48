"""The guided setpoints the fake vehicle is given, and how long they last.

``GuidedInputs`` is the part of ``sitl.vehicle.Vehicle`` that the MAVLink face feeds with
setpoints (the caller checks the mode): a yaw rate (until GUID_TIMEOUT), an attitude
(ATTITUDE_TIMEOUT_S, as ArduPlane), a heading hold, an altitude target (held within the
airframe's range; above terrain, it follows the ground below the aircraft), a guided speed
and DO_CHANGE_SPEED's speed. Expired setpoints are dropped with a STATUSTEXT. Pure: time is
the vehicle's ``time_s``.
"""

from __future__ import annotations

import math

from sitl.params import Tuning
from sitl.vehicle_values import SEVERITY_NOTICE, AttitudeSetpoint, HeadingHold

ATTITUDE_TIMEOUT_S = 3.0
"""An attitude setpoint older than this [s] is dropped (as ArduPlane)."""
ALT_TARGET_MIN_M = -1_000.0
"""Lowest altitude target above home [m]: below home is the ground (the model stops there)."""
ALT_TARGET_MAX_M = 10_000.0
"""Highest altitude target above home [m]: above a small fixed-wing aircraft's ceiling."""


class GuidedInputs:
    """The guided setpoints and speed overrides of a vehicle (mixed into ``Vehicle``)."""

    time_s: float
    tuning: Tuning
    alt_target_m: float
    yaw_rate_setpoint: tuple[float, float] | None
    attitude_setpoint: AttitudeSetpoint | None
    heading_hold: HeadingHold | None
    guided_speed_m_s: float | None
    speed_override_m_s: float | None
    terrain_alt_m: float | None = None  # an altitude target above terrain, followed as the aircraft flies

    def set_yaw_rate(self, rate_rad_s: float) -> None:
        """A yaw-rate setpoint [rad/s, + right], flown until GUID_TIMEOUT."""
        self.yaw_rate_setpoint = (rate_rad_s, self.time_s)

    def set_attitude(self, roll_rad: float, pitch_rad: float | None, thrust: float | None) -> None:
        """An attitude setpoint (see ``AttitudeSetpoint``), flown for ATTITUDE_TIMEOUT_S."""
        self.attitude_setpoint = AttitudeSetpoint(roll_rad=roll_rad, pitch_rad=pitch_rad,
                                                  thrust=thrust, time_s=self.time_s)

    def set_heading_hold(self, hold: HeadingHold | None) -> None:
        """Hold a course or heading; None cancels the hold."""
        self.heading_hold = hold

    def set_alt_target(self, alt_m: float) -> None:
        """New altitude target above home [m], held within the airframe's range (NaN: ignored)."""
        if not math.isnan(alt_m):
            self.terrain_alt_m = None
            self._hold_alt(alt_m)

    def set_terrain_alt_target(self, alt_m: float) -> None:
        """New altitude target above the terrain [m], followed over the ground (NaN: ignored)."""
        if not math.isnan(alt_m):
            self.terrain_alt_m = alt_m
            self.follow_terrain()

    def follow_terrain(self) -> None:
        """Move a terrain-relative altitude target to the ground under the aircraft now."""
        if self.terrain_alt_m is not None:
            self._hold_alt(self.ground_above_home_m() + self.terrain_alt_m)

    def _hold_alt(self, alt_m: float) -> None:
        self.alt_target_m = min(max(alt_m, ALT_TARGET_MIN_M), ALT_TARGET_MAX_M)

    def ground_above_home_m(self) -> float:
        """The ground's height above home under the aircraft [m] (the vehicle's terrain)."""
        raise NotImplementedError

    def set_guided_speed(self, airspeed_m_s: float) -> None:
        """GUIDED_CHANGE_SPEED: airspeed [m/s] while in GUIDED."""
        self.guided_speed_m_s = airspeed_m_s

    def set_speed(self, airspeed_m_s: float) -> None:
        """DO_CHANGE_SPEED: new airspeed for the rest of the flight."""
        self.speed_override_m_s = airspeed_m_s

    def _clear_guided(self) -> None:
        self.yaw_rate_setpoint = None
        self.attitude_setpoint = None
        self.heading_hold = None
        self.guided_speed_m_s = None

    def _expire_setpoints(self) -> None:
        now = self.time_s
        att = self.attitude_setpoint
        if att is not None and now - att.time_s > ATTITUDE_TIMEOUT_S:
            self.attitude_setpoint = None
            self._say(SEVERITY_NOTICE, "Guided: attitude setpoint timeout, " + self._fallback_name())
        if self.yaw_rate_setpoint is not None and now - self.yaw_rate_setpoint[1] > self.tuning.yaw_rate_timeout_s:
            self.yaw_rate_setpoint = None
            self._say(SEVERITY_NOTICE, "Guided: yaw rate setpoint timeout, " + self._fallback_name())

    def _fallback_name(self) -> str:
        return "holding heading" if self.heading_hold is not None else "loitering"

    def _say(self, severity: int, text: str) -> None:
        raise NotImplementedError
