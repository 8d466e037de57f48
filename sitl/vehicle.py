"""The simulated aircraft: its state, mode, guided setpoints and the stored mission it flies,
driven by simulated time (``step()`` advances one 50 Hz physics step).

No sockets and no clock: the MAVLink side (sitl/autopilot.py) decodes messages into the
calls below and reads the state back for telemetry. What the vehicle wants to say
(STATUSTEXT, MISSION_ITEM_REACHED) is queued in ``events``.

Modes use ArduPlane's numbers (``carrot_mav.core.modes.ArduPlaneMode``). Start state:
airborne, armed, ``alt_m`` above home, LOITER around home; or (``on_ground``) at rest on the
runway at home, disarmed, in MANUAL. AUTO flies a NAV_TAKEOFF and a NAV_LAND itself
(sitl/ground.py); the wheels hold the aircraft on the ground. Guided control follows
ArduPlane's priority (mode_guided.cpp): a fresh attitude setpoint (3 s), then (generic only)
a fresh yaw-rate setpoint (GUID_TIMEOUT), then a heading hold, else a loiter around the
guided point. The control in each mode is in sitl/control.py; AUTO in sitl/auto.py.

Targets never leave the airframe's range, whatever the input: altitude targets are held
within [ALT_TARGET_MIN_M, ALT_TARGET_MAX_M] above home and airspeed targets within
[AIRSPEED_MIN, AIRSPEED_MAX], so the state stays finite and every telemetry field fits.
AUTO with nothing to fly (the mission cleared or emptied under it, or an item the core
cannot fly) stops the mission and loiters where the aircraft is, in LOITER, and says so.
"""

from __future__ import annotations

import math
from dataclasses import replace

from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.mission import MissionItem
from carrot_mav.core.model import AircraftState, Command, ModelParams, step
from carrot_mav.core.modes import ArduPlaneMode as Mode
from sitl import control, ground
from sitl.auto import MissionRunner
from sitl.localgeo import ne_to_latlon
from sitl.params import Tuning
from sitl.personality import Personality
from sitl.vehicle_values import (
    SEVERITY_INFO,
    SEVERITY_NOTICE,
    SEVERITY_WARNING,
    AttitudeSetpoint,
    HeadingHold,
    ItemReached,
    NavOutput,
    StatusText,
    VehicleEvent,
)

FLOWN_MODES = frozenset({Mode.MANUAL, Mode.CIRCLE, Mode.FBWA, Mode.AUTO, Mode.RTL, Mode.LOITER, Mode.GUIDED})
"""The ArduPlane modes this vehicle flies; any other mode number is refused."""
PHYSICS_DT_S = 0.02
"""Simulated time of one physics step [s] (50 Hz)."""
ATTITUDE_TIMEOUT_S = 3.0
"""An attitude setpoint older than this [s] is dropped (as ArduPlane)."""
ALT_TARGET_MIN_M = -1_000.0
"""Lowest altitude target above home [m]: below home is the ground (the model stops there)."""
ALT_TARGET_MAX_M = 10_000.0
"""Highest altitude target above home [m]: above a small fixed-wing aircraft's ceiling."""


class Vehicle:
    """One simulated fixed-wing aircraft and its autopilot's flight modes (see the module doc)."""

    announces_modes = True  # a "Mode NAME" STATUSTEXT at each mode change (ArduPilot does, PX4 does not)
    mission_seq_offset = 0  # seq of an item in AUTO minus its seq on the wire (1 if the wire has no home item)

    def __init__(self, *, home: GeoPoint, personality: Personality, tuning: Tuning,
                 heading_rad: float = 0.0, alt_m: float = 100.0, on_ground: bool = False) -> None:
        self.home = home
        self.personality = personality
        self.tuning = tuning
        self.time_s = 0.0
        self.steps = 0
        self.on_ground = on_ground
        self.state = AircraftState(north_m=0.0, east_m=0.0, alt_m=0.0 if on_ground else alt_m,
                                   heading_rad=heading_rad,
                                   airspeed_m_s=0.0 if on_ground else tuning.cruise_airspeed_m_s)
        self.armed = not on_ground
        self.mode = Mode.MANUAL if on_ground else Mode.LOITER
        self.alt_target_m = self.state.alt_m
        self.takeoff: ground.Takeoff | None = None
        self.landing: ground.Landing | None = None
        self.centre = PointNE(north_m=0.0, east_m=0.0)  # loiter centre / guided point
        self.events: list[VehicleEvent] = []
        self.nav = NavOutput()
        self.throttle = control.CRUISE_THROTTLE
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
        """Where the aircraft is, local north / east of home [m]."""
        return PointNE(north_m=self.state.north_m, east_m=self.state.east_m)

    @property
    def alt_amsl_m(self) -> float:
        """Altitude above mean sea level [m]."""
        return self.home.alt_m + self.state.alt_m

    @property
    def airspeed_target_m_s(self) -> float:
        """The airspeed the vehicle is flying for [m/s]."""
        return self._airspeed_target()

    def latlon(self) -> tuple[float, float]:
        """Latitude, longitude [deg] of the aircraft (computed once per step)."""
        if self._geo_cache is None or self._geo_cache[0] != self.steps:
            lat, lon = ne_to_latlon(self.state.north_m, self.state.east_m, self.home, self.home.alt_m)
            self._geo_cache = (self.steps, lat, lon)
        return self._geo_cache[1], self._geo_cache[2]

    def ground_velocity(self) -> tuple[float, float]:
        """Velocity over ground, north and east [m/s], in the present wind."""
        return self.state.ground_velocity(self.tuning.wind)

    def local(self, lat_deg: float, lon_deg: float) -> PointNE:
        """A geodetic point as local north / east of home [m]."""
        return self.runner.local(lat_deg, lon_deg)

    # ---- mode and arming -----------------------------------------------------------
    def set_mode(self, mode: int) -> bool:
        """Enter a mode; False if it is not one this vehicle flies (or AUTO without a mission)."""
        if mode not in FLOWN_MODES:
            return False
        mode = Mode(mode)
        if mode == Mode.AUTO and not self.runner.has_mission:
            self._say(SEVERITY_WARNING, "Mode change to AUTO failed: no mission")
            return False
        previous = self.mode
        self.mode = mode
        self._clear_guided()
        if previous == Mode.AUTO:
            self.runner.stop()
        if mode in (Mode.LOITER, Mode.CIRCLE, Mode.GUIDED):
            self.centre = self.position
            self.alt_target_m = self.state.alt_m
        elif mode in (Mode.MANUAL, Mode.FBWA):
            self.alt_target_m = self.state.alt_m
        elif mode == Mode.RTL:
            self.centre = PointNE(north_m=0.0, east_m=0.0)
            rtl = self.tuning.rtl_alt_m
            self.alt_target_m = self.state.alt_m if rtl is None else rtl
        elif mode == Mode.AUTO:
            self.runner.start()
        if mode != previous and self.announces_modes:
            self._say(SEVERITY_INFO, f"Mode {mode.name}")
        return True

    def arm(self, armed: bool) -> None:
        """Arm or disarm (disarmed: throttle 0, it glides down)."""
        self.armed = armed

    # ---- guided setpoints (the caller checks the mode) -------------------------------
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
            self.alt_target_m = min(max(alt_m, ALT_TARGET_MIN_M), ALT_TARGET_MAX_M)

    def set_guided_speed(self, airspeed_m_s: float) -> None:
        """GUIDED_CHANGE_SPEED: airspeed [m/s] while in GUIDED."""
        self.guided_speed_m_s = airspeed_m_s

    def set_speed(self, airspeed_m_s: float) -> None:
        """DO_CHANGE_SPEED: new airspeed for the rest of the flight."""
        self.speed_override_m_s = airspeed_m_s

    def reposition(self, point: PointNE, alt_m: float | None) -> None:
        """DO_REPOSITION: enter GUIDED if needed and loiter around ``point``."""
        if self.mode != Mode.GUIDED:
            self.set_mode(Mode.GUIDED)
        self._clear_guided()
        self.centre = point
        if alt_m is not None:
            self.set_alt_target(alt_m)

    def load_mission(self, items: tuple[MissionItem, ...]) -> None:
        """A new stored mission (item 0 = home). In AUTO: flown on from the current item, or,
        if it leaves nothing to fly, the mission stops and the aircraft loiters where it is."""
        self.runner.load(items)
        if self.mode == Mode.AUTO and not self.runner.has_mission:
            self._leave_auto("Mission cleared")

    def set_tuning(self, tuning: Tuning) -> None:
        """New parameters, in effect from the next step."""
        self.tuning = tuning

    # ---- physics -------------------------------------------------------------------
    def step(self) -> None:
        """Advance one physics step (PHYSICS_DT_S of simulated time)."""
        self._expire_setpoints()
        self._mission_phase()
        self.state = self._ground_step() if self.on_ground else self._flight_step()
        self.time_s += PHYSICS_DT_S
        self.steps += 1
        if self.mode == Mode.AUTO:
            for seq in (item - self.mission_seq_offset for item in self.runner.take_reached()):
                self.events.append(ItemReached(seq=seq))
                self._say(SEVERITY_INFO, f"Reached waypoint #{seq}")
            if self.runner.just_completed():
                self._say(SEVERITY_INFO, "Mission complete")
                if self.personality.rtl_at_mission_end and not self.on_ground:
                    self.set_mode(Mode.RTL)

    def _flight_step(self) -> AircraftState:
        command, speed = self._lateral_command(), self._airspeed_target()
        alt_target, throttle = self._vertical(speed)
        self.throttle = throttle
        params = ModelParams(bank_limit_rad=min(self.tuning.bank_limit_rad, 1.4),
                             turn_efficiency=self.tuning.turn_efficiency)
        if throttle < control.CRUISE_THROTTLE:  # less power: the nose goes down to keep speed, and some speed goes
            speed *= 1.0 - 0.3 * (control.CRUISE_THROTTLE - throttle)
        new = step(self.state, command, params, self.tuning.wind, PHYSICS_DT_S,
                   alt_target_m=alt_target, airspeed_target_m_s=speed)
        if new.alt_m <= 0.0 and (self.landing is not None or not self.armed):  # the wheels touch
            new = replace(new, alt_m=0.0, climb_rate_m_s=0.0, bank_rad=0.0, turn_rate_rad_s=0.0)
            self._touch_down()
        elif new.alt_m < 0.0:  # flown into the ground by a mode's target: held at it, still flying
            new = replace(new, alt_m=0.0, climb_rate_m_s=0.0)
        return new

    def _vertical(self, speed_m_s: float) -> tuple[float, float]:
        """Altitude target and throttle: AUTO's take-off and landing, else the mode's control."""
        if self.armed and self.takeoff is not None:
            return self.takeoff.alt_m, 1.0
        if self.armed and self.landing is not None:
            target = self.landing.alt_target_m(self.state, ModelParams().alt_tau_s,
                                               self.state.ground_speed_m_s(self.tuning.wind))
            return target, 0.0 if self.landing.flaring(self.state) else 0.35
        attitude = self.attitude_setpoint if self.mode == Mode.GUIDED else None
        return control.vertical(self.state, armed=self.armed, attitude=attitude, alt_target_m=self.alt_target_m,
                                airspeed_target_m_s=speed_m_s)

    def _ground_step(self) -> AircraftState:
        """On the wheels: the take-off roll (AUTO, armed), else braking to a stop."""
        rolling = self.takeoff is not None and self.armed and self.mode == Mode.AUTO
        self.throttle = 1.0 if rolling else 0.0
        _, self.nav = control.external(Command(bank_rad=0.0), self.state, self.state.heading_rad)
        new = ground.roll_on_ground(self.state, ground.TAKEOFF_ACCEL_M_S2 if rolling else -ground.BRAKE_M_S2,
                                    PHYSICS_DT_S)
        if rolling and new.airspeed_m_s >= self.tuning.airspeed_min_m_s:
            self.on_ground = False
            self._say(SEVERITY_INFO, "Takeoff: airborne")
        elif not rolling and ground.stopped(new) and self.armed and self.runner.complete:
            self.armed = False
            self._say(SEVERITY_INFO, "Landed: disarmed")
        return new

    def _touch_down(self) -> None:
        self.on_ground = True
        if self.landing is not None:
            self.runner.finish_landing()
            self._say(SEVERITY_INFO, "Touchdown")
            self.landing = None

    def _mission_phase(self) -> None:
        """AUTO's own take-off and landing: begin them, and end the take-off at its altitude."""
        if self.mode != Mode.AUTO:
            self.takeoff = self.landing = None
            return
        self.takeoff, self.landing, said = ground.next_phase(self.takeoff, self.landing, self.runner, self.state,
                                                             home_alt_m=self.home.alt_m, on_ground=self.on_ground)
        for text in said:
            self._say(SEVERITY_INFO, text)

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
        if self.mode == Mode.AUTO:
            return self._auto_command()
        command, self.nav = self._mode_command()
        return command

    def _mode_command(self) -> tuple[Command, NavOutput]:
        mode, state = self.mode, self.state
        if mode in (Mode.MANUAL, Mode.FBWA):
            return control.external(Command(bank_rad=0.0), state, state.heading_rad)
        if mode == Mode.GUIDED and self.attitude_setpoint is not None:
            return control.external(Command(bank_rad=self.attitude_setpoint.roll_rad), state, state.heading_rad)
        if mode == Mode.GUIDED and self.yaw_rate_setpoint is not None:
            return control.external(Command(turn_rate_rad_s=self.yaw_rate_setpoint[0]), state, state.heading_rad)
        if mode == Mode.GUIDED and self.heading_hold is not None:
            return control.heading_hold(state, self.tuning, self.heading_hold, self.personality)
        clockwise = True if mode == Mode.GUIDED else self.tuning.loiter_clockwise  # ArduPlane's guided loiter
        return control.loiter(state, self.tuning, self.centre, clockwise)

    def _auto_command(self) -> Command:
        if self.takeoff is not None:  # wings level on the runway heading
            command = Command(bank_rad=self.takeoff.bank_rad(self.state, self.tuning.bank_limit_rad))
            command, self.nav = control.external(command, self.state, self.takeoff.heading_rad)
            return command
        try:
            guidance = self.runner.update(self.state, self.tuning, self.time_s)
        except (ValueError, ArithmeticError) as exc:  # an item the core cannot fly: never fatal
            self._leave_auto(f"Mission item {self.runner.current_seq} not flyable ({type(exc).__name__})")
            return self._lateral_command()
        self.set_alt_target(self.runner.alt_m(self.alt_target_m))
        bank = control.autopilot_bank(guidance.lateral_accel_m_s2, self.tuning)
        here = self.position
        self.nav = NavOutput(bank_rad=bank, desired_course_rad=guidance.desired_course_rad,
                             target_bearing_rad=self.runner.target_bearing(here),
                             target_dist_m=self.runner.target_dist(here), xtrack_m=guidance.xtrack_m)
        return Command(bank_rad=bank)

    def _leave_auto(self, reason: str) -> None:
        self.set_mode(Mode.LOITER)
        self._say(SEVERITY_WARNING, f"{reason}: loitering")

    def _airspeed_target(self) -> float:
        if self.landing is not None:  # the approach speed (TECS_LAND_ARSPD unset: between min and cruise)
            return 0.5 * (self.tuning.airspeed_min_m_s + self.tuning.cruise_airspeed_m_s)
        commanded = self.speed_override_m_s
        if self.mode == Mode.GUIDED and self.guided_speed_m_s is not None:
            commanded = self.guided_speed_m_s
        elif self.mode == Mode.AUTO and self.runner.speed_m_s is not None:
            commanded = self.runner.speed_m_s
        if not commanded or math.isnan(commanded):
            return self.tuning.cruise_airspeed_m_s
        return min(max(commanded, self.tuning.airspeed_min_m_s), self.tuning.airspeed_max_m_s)

    def _clear_guided(self) -> None:
        self.yaw_rate_setpoint = None
        self.attitude_setpoint = None
        self.heading_hold = None
        self.guided_speed_m_s = None

    def _say(self, severity: int, text: str) -> None:
        self.events.append(StatusText(severity=severity, text=text))

    def take_events(self) -> list[VehicleEvent]:
        """The queued events, oldest first; the queue is emptied."""
        events, self.events = self.events, []
        return events
