"""The simulated aircraft: modes, guided setpoints and the autopilot's own navigation,
driven by simulated time (``step()`` advances one 50 Hz physics step).

No sockets and no clock: the MAVLink side (sitl/autopilot.py) decodes messages into the
calls below and reads the state back for telemetry. What the vehicle wants to say
(STATUSTEXT, MISSION_ITEM_REACHED) is queued in ``events``.

Modes use ArduPlane's numbers. Start state: airborne, armed, ``alt_m`` above home,
LOITER around home. Guided control follows ArduPlane's priority (mode_guided.cpp):
a fresh attitude setpoint (3 s), then (generic only) a fresh yaw-rate setpoint
(GUID_TIMEOUT), then a heading hold, else a loiter around the guided point.

The autopilot's own navigation (loiter, heading hold, AUTO) asks for the bank that gives
its lateral acceleration with the airframe's turn efficiency taken into account, as an
autopilot tuned to its airframe would; a bank commanded from outside
(SET_ATTITUDE_TARGET) is flown as given and meets the full efficiency loss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GeoPoint, PointNE
from sitl.auto import MissionRunner
from sitl.localgeo import ne_to_latlon
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.model import AircraftState, Command, ModelParams, bank_for_accel, step
from sitl.nav import heading_hold_bank, loiter_lateral_accel
from sitl.params import Tuning
from sitl.personality import Personality

MANUAL, CIRCLE, FBWA, AUTO, RTL, LOITER, GUIDED = 0, 1, 5, 10, 11, 12, 15
MODE_NAMES = {MANUAL: "MANUAL", CIRCLE: "CIRCLE", FBWA: "FBWA", AUTO: "AUTO", RTL: "RTL",
              LOITER: "LOITER", GUIDED: "GUIDED"}
PHYSICS_DT_S = 0.02
ATTITUDE_TIMEOUT_S = 3.0
CRUISE_THROTTLE = 0.5
THROTTLE_CLIMB_M_S = 3.5  # climb (or sink) per unit of throttle away from cruise; 0 = -3.5 m/s
SEVERITY_WARNING, SEVERITY_NOTICE, SEVERITY_INFO = 4, 5, 6


@dataclass(frozen=True, kw_only=True, slots=True)
class StatusText:
    severity: int
    text: str


@dataclass(frozen=True, kw_only=True, slots=True)
class ItemReached:
    seq: int


@dataclass(frozen=True, kw_only=True, slots=True)
class AttitudeSetpoint:
    """A SET_ATTITUDE_TARGET as ArduPlane reads it: roll always; pitch (None = the
    autopilot's own) and thrust in [0, 1] (None = the autopilot's own throttle)."""

    roll_rad: float
    pitch_rad: float | None
    thrust: float | None
    time_s: float


@dataclass(frozen=True, kw_only=True, slots=True)
class HeadingHold:
    """GUIDED_CHANGE_HEADING: hold a course (``use_course``) or heading [rad]."""

    target_rad: float
    use_course: bool
    accel_limit_m_s2: float


@dataclass(frozen=True, kw_only=True, slots=True)
class NavOutput:
    """What NAV_CONTROLLER_OUTPUT reports [rad, m]."""

    bank_rad: float = 0.0
    pitch_rad: float = 0.0
    desired_course_rad: float = 0.0
    target_bearing_rad: float = 0.0
    target_dist_m: float = 0.0
    xtrack_m: float = 0.0


class Vehicle:
    def __init__(self, *, home: GeoPoint, personality: Personality, tuning: Tuning,
                 heading_rad: float = 0.0, alt_m: float = 100.0) -> None:
        self.home = home
        self.personality = personality
        self.tuning = tuning
        self.time_s = 0.0
        self.steps = 0
        self.state = AircraftState(north_m=0.0, east_m=0.0, alt_m=alt_m, heading_rad=heading_rad,
                                   airspeed_m_s=tuning.cruise_airspeed_m_s)
        self.armed = True
        self.mode = LOITER
        self.alt_target_m = alt_m
        self.centre = PointNE(north_m=0.0, east_m=0.0)  # loiter centre / guided point
        self.events: list[StatusText | ItemReached] = []
        self.nav = NavOutput()
        self.throttle = CRUISE_THROTTLE
        self.yaw_rate_setpoint: tuple[float, float] | None = None  # (rate, time)
        self.attitude_setpoint: AttitudeSetpoint | None = None
        self.heading_hold: HeadingHold | None = None
        self.guided_speed_m_s: float | None = None
        self.speed_override_m_s: float | None = None
        self.runner = MissionRunner(home, law=personality.auto_law)
        self._geo_cache: tuple[int, float, float] | None = None

    # ---- queries -------------------------------------------------------------------
    @property
    def position(self) -> PointNE:
        return PointNE(north_m=self.state.north_m, east_m=self.state.east_m)

    @property
    def alt_amsl_m(self) -> float:
        return self.home.alt_m + self.state.alt_m

    @property
    def airspeed_target_m_s(self) -> float:
        return self._airspeed_target()

    def latlon(self) -> tuple[float, float]:
        """Latitude, longitude [deg] of the aircraft (computed once per step)."""
        if self._geo_cache is None or self._geo_cache[0] != self.steps:
            lat, lon = ne_to_latlon(self.state.north_m, self.state.east_m, self.home, self.home.alt_m)
            self._geo_cache = (self.steps, lat, lon)
        return self._geo_cache[1], self._geo_cache[2]

    def ground_velocity(self) -> tuple[float, float]:
        return self.state.ground_velocity(self.tuning.wind)

    def local(self, lat_deg: float, lon_deg: float) -> PointNE:
        return self.runner.local(lat_deg, lon_deg)

    # ---- mode and arming -----------------------------------------------------------
    def set_mode(self, mode: int) -> bool:
        """Enter a mode; False if it is not one this vehicle flies (or AUTO without a mission)."""
        if mode not in MODE_NAMES:
            return False
        if mode == AUTO and not self.runner.has_mission:
            self._say(SEVERITY_WARNING, "Mode change to AUTO failed: no mission")
            return False
        previous = self.mode
        self.mode = mode
        self._clear_guided()
        if previous == AUTO:
            self.runner.stop()
        here = self.position
        if mode in (LOITER, CIRCLE, GUIDED):
            self.centre = here
            self.alt_target_m = self.state.alt_m
        elif mode in (MANUAL, FBWA):
            self.alt_target_m = self.state.alt_m
        elif mode == RTL:
            self.centre = PointNE(north_m=0.0, east_m=0.0)
            rtl = self.tuning.rtl_alt_m
            self.alt_target_m = self.state.alt_m if rtl is None else rtl
        elif mode == AUTO:
            self.runner.start()
        if mode != previous:
            self._say(SEVERITY_INFO, f"Mode {MODE_NAMES[mode]}")
        return True

    def arm(self, armed: bool) -> None:
        self.armed = armed

    # ---- guided setpoints (the caller checks the mode) -------------------------------
    def set_yaw_rate(self, rate_rad_s: float) -> None:
        self.yaw_rate_setpoint = (rate_rad_s, self.time_s)

    def set_attitude(self, roll_rad: float, pitch_rad: float | None, thrust: float | None) -> None:
        self.attitude_setpoint = AttitudeSetpoint(roll_rad=roll_rad, pitch_rad=pitch_rad,
                                                  thrust=thrust, time_s=self.time_s)

    def set_heading_hold(self, hold: HeadingHold | None) -> None:
        self.heading_hold = hold

    def set_alt_target(self, alt_m: float) -> None:
        """New altitude target above home [m]."""
        self.alt_target_m = alt_m

    def set_guided_speed(self, airspeed_m_s: float) -> None:
        self.guided_speed_m_s = airspeed_m_s

    def set_speed(self, airspeed_m_s: float) -> None:
        """DO_CHANGE_SPEED: new airspeed for the rest of the flight."""
        self.speed_override_m_s = airspeed_m_s

    def reposition(self, point: PointNE, alt_m: float | None) -> None:
        """DO_REPOSITION: enter GUIDED if needed and loiter around ``point``."""
        if self.mode != GUIDED:
            self.set_mode(GUIDED)
        self._clear_guided()
        self.centre = point
        if alt_m is not None:
            self.alt_target_m = alt_m

    def set_tuning(self, tuning: Tuning) -> None:
        self.tuning = tuning

    # ---- physics -------------------------------------------------------------------
    def step(self) -> None:
        """Advance one physics step (PHYSICS_DT_S of simulated time)."""
        self._expire_setpoints()
        command, speed = self._lateral_command(), self._airspeed_target()
        alt_target, throttle = self._vertical()
        self.throttle = throttle
        params = ModelParams(bank_limit_rad=min(self.tuning.bank_limit_rad, 1.4),
                             turn_efficiency=self.tuning.turn_efficiency)
        if throttle < CRUISE_THROTTLE:  # less power: the nose goes down to keep speed, and some speed goes
            speed *= 1.0 - 0.3 * (CRUISE_THROTTLE - throttle)
        new = step(self.state, command, params, self.tuning.wind, PHYSICS_DT_S,
                   alt_target_m=alt_target, airspeed_target_m_s=speed)
        if new.alt_m < 0.0:  # on the ground: stop there
            new = replace(new, alt_m=0.0, climb_rate_m_s=0.0, airspeed_m_s=0.0 if not self.armed else new.airspeed_m_s)
        self.state = new
        self.time_s += PHYSICS_DT_S
        self.steps += 1
        if self.mode == AUTO:
            for seq in self.runner.take_reached():
                self.events.append(ItemReached(seq=seq))
                self._say(SEVERITY_INFO, f"Reached waypoint #{seq}")
            if self.runner.just_completed():
                self._say(SEVERITY_INFO, "Mission complete")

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

    def _lateral_command(self) -> Command:
        mode = self.mode
        if mode in (MANUAL, FBWA):
            return self._record(Command(bank_rad=0.0), self.state.heading_rad)
        if mode == AUTO:
            guidance = self.runner.update(self.state, self.tuning, self.time_s)
            self.alt_target_m = self.runner.alt_m(self.alt_target_m)
            bank = self._bank_for(guidance.lateral_accel_m_s2)
            self.nav = NavOutput(bank_rad=bank, desired_course_rad=guidance.desired_course_rad,
                                 target_bearing_rad=self.runner.target_bearing(self.position),
                                 target_dist_m=self.runner.target_dist(self.position),
                                 xtrack_m=guidance.xtrack_m)
            return Command(bank_rad=bank)
        if mode == GUIDED:
            if self.attitude_setpoint is not None:
                return self._record(Command(bank_rad=self.attitude_setpoint.roll_rad), self.state.heading_rad)
            if self.yaw_rate_setpoint is not None:
                return self._record(Command(turn_rate_rad_s=self.yaw_rate_setpoint[0]), self.state.heading_rad)
            if self.heading_hold is not None:
                return self._heading_command(self.heading_hold)
        return self._loiter_command()

    def _record(self, command: Command, course_rad: float) -> Command:
        bank = command.bank_rad if command.bank_rad is not None else self.state.bank_rad
        self.nav = NavOutput(bank_rad=bank, desired_course_rad=course_rad, target_bearing_rad=course_rad)
        return command

    def _heading_command(self, hold: HeadingHold) -> Command:
        current = self.state.course_rad(self.tuning.wind) if hold.use_course else self.state.heading_rad
        error = wrap_pi(hold.target_rad - current)
        bank = heading_hold_bank(error, hold.accel_limit_m_s2 / self.tuning.turn_efficiency,
                                 self.tuning.bank_limit_rad)
        return self._record(Command(bank_rad=bank), hold.target_rad)

    def _loiter_command(self) -> Command:
        vn, ve = self.ground_velocity()
        gains = L1Params(period_s=self.tuning.l1_period_s, damping=self.tuning.l1_damping, xtrack_i_gain=0.02,
                         wp_radius_m=self.tuning.acceptance_radius_m, bank_limit_rad=self.tuning.bank_limit_rad)
        radius, clockwise = self.tuning.loiter_radius_m, self.tuning.loiter_clockwise
        if self.mode == GUIDED:
            clockwise = True  # ArduPlane's guided loiter
        c = self.centre
        accel = loiter_lateral_accel(self.state.north_m, self.state.east_m, vn, ve, c.north_m, c.east_m,
                                     radius, clockwise, gains)
        bank = self._bank_for(accel)
        dn, de = c.north_m - self.state.north_m, c.east_m - self.state.east_m
        dist = math.hypot(dn, de)
        self.nav = NavOutput(bank_rad=bank, desired_course_rad=self.state.course_rad(self.tuning.wind),
                             target_bearing_rad=math.atan2(de, dn), target_dist_m=dist,
                             xtrack_m=dist - radius)
        return Command(bank_rad=bank)

    def _bank_for(self, accel_m_s2: float) -> float:
        """Bank the autopilot's own navigation asks for: it knows its airframe's turn
        efficiency (an external bank command does not get this correction)."""
        return bank_for_accel(accel_m_s2 / self.tuning.turn_efficiency, self.tuning.bank_limit_rad)

    def _airspeed_target(self) -> float:
        speed = self.speed_override_m_s or self.tuning.cruise_airspeed_m_s
        if self.mode == GUIDED and self.guided_speed_m_s is not None:
            speed = self.guided_speed_m_s
        elif self.mode == AUTO and self.runner.speed_m_s is not None:
            speed = self.runner.speed_m_s
        return speed

    def _vertical(self) -> tuple[float, float]:
        """Altitude target for the model and the throttle (0..1) being used."""
        att = self.attitude_setpoint if self.mode == GUIDED else None
        tau = ModelParams().alt_tau_s
        here = self.state.alt_m
        if not self.armed:
            return here - THROTTLE_CLIMB_M_S * tau, 0.0
        if att is not None and att.thrust is not None:
            climb = (att.thrust - CRUISE_THROTTLE) / CRUISE_THROTTLE * THROTTLE_CLIMB_M_S
            return here + climb * tau, att.thrust
        if att is not None and att.pitch_rad is not None:
            return here + self.state.airspeed_m_s * math.sin(att.pitch_rad) * tau, CRUISE_THROTTLE
        climb = self.state.climb_rate_m_s
        throttle = CRUISE_THROTTLE + 0.1 * climb + 0.05 * (self._airspeed_target() - self.state.airspeed_m_s)
        return self.alt_target_m, min(max(throttle, 0.0), 1.0)

    def _clear_guided(self) -> None:
        self.yaw_rate_setpoint = None
        self.attitude_setpoint = None
        self.heading_hold = None
        self.guided_speed_m_s = None

    def _say(self, severity: int, text: str) -> None:
        self.events.append(StatusText(severity=severity, text=text))

    def take_events(self) -> list[StatusText | ItemReached]:
        events, self.events = self.events, []
        return events
