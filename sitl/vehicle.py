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
from sitl.guided import ALT_TARGET_MAX_M as ALT_TARGET_MAX_M  # re-exported: the target range
from sitl.guided import ALT_TARGET_MIN_M as ALT_TARGET_MIN_M
from sitl.guided import GuidedInputs
from sitl.localgeo import ne_to_latlon
from sitl.params import Tuning
from sitl.personality import Personality
from sitl.terrain import Terrain
from sitl.vehicle_values import (
    SEVERITY_INFO,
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


class Vehicle(GuidedInputs):
    """One simulated fixed-wing aircraft and its autopilot's flight modes (see the module doc);
    the guided setpoints it is given are ``GuidedInputs``' (sitl/guided.py)."""

    announces_modes = True  # a "Mode NAME" STATUSTEXT at each mode change (ArduPilot does, PX4 does not)
    mission_seq_offset = 0  # seq of an item in AUTO minus its seq on the wire (1 if the wire has no home item)

    def __init__(self, *, home: GeoPoint, personality: Personality, tuning: Tuning,
                 heading_rad: float = 0.0, alt_m: float = 100.0, on_ground: bool = False,
                 terrain: Terrain | None = None) -> None:
        self.home = home
        self.personality = personality
        self.tuning = tuning
        self.time_s = 0.0
        self.steps = 0
        self.field = ground.Airfield(on_ground=on_ground)  # AUTO's own take-off and landing
        self.terrain = terrain or Terrain(flat_alt_m=home.alt_m)
        self.state = AircraftState(north_m=0.0, east_m=0.0, alt_m=0.0 if on_ground else alt_m, heading_rad=heading_rad,
                                   airspeed_m_s=0.0 if on_ground else tuning.cruise_airspeed_m_s)
        self.armed = not on_ground
        self.mode = Mode.MANUAL if on_ground else Mode.LOITER
        self.alt_target_m = self.state.alt_m
        self.centre = PointNE(north_m=0.0, east_m=0.0)  # loiter centre / guided point
        self.events: list[VehicleEvent] = []
        self.nav = NavOutput()
        self.throttle = control.CRUISE_THROTTLE
        self.yaw_rate_setpoint: tuple[float, float] | None = None  # (rate, time)
        self.attitude_setpoint: AttitudeSetpoint | None = None
        self.heading_hold: HeadingHold | None = None
        self.guided_speed_m_s: float | None = None
        self.speed_override_m_s: float | None = None
        self.runner = MissionRunner(home, law=personality.auto_law, stored_forms=personality.frameless_commands)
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

    def ground_above_home_m(self) -> float:
        """The ground's height above home under the aircraft [m] (flat at 0 without a terrain grid)."""
        return self.terrain.height_amsl_m(self.state.north_m, self.state.east_m) - self.home.alt_m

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
        self.terrain_alt_m = None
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

    # ---- guided (the setpoints themselves: sitl/guided.py) ----------------------------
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
        for text in self.field.update(self.runner, self.state, in_auto=self.mode == Mode.AUTO,
                                      home_alt_m=self.home.alt_m):
            self._say(SEVERITY_INFO, text)
        self.state = self._ground_step() if self.field.on_ground else self._flight_step()
        self.time_s += PHYSICS_DT_S
        self.steps += 1
        if self.mode == Mode.AUTO:
            for seq in (item - self.mission_seq_offset for item in self.runner.take_reached()):
                self.events.append(ItemReached(seq=seq))
                self._say(SEVERITY_INFO, f"Reached waypoint #{seq}")
            if self.runner.just_completed():  # what AUTO says and does then is the personality's
                self._say(SEVERITY_INFO, self.personality.mission_end_text(landed=self.field.on_ground))
                if self.personality.mode_at_mission_end is not None and not self.field.on_ground:
                    self.set_mode(self.personality.mode_at_mission_end)

    def _flight_step(self) -> AircraftState:
        self.follow_terrain()
        command, speed = self._lateral_command(), self._airspeed_target()
        attitude = self.attitude_setpoint if self.mode == Mode.GUIDED else None
        alt_target, throttle = (self.armed and self.field.vertical(self.state, self.tuning.wind,
                                                                   ModelParams().alt_tau_s)) or control.vertical(
            self.state, armed=self.armed, attitude=attitude, alt_target_m=self.alt_target_m, airspeed_target_m_s=speed)
        self.throttle = throttle
        params = ModelParams(bank_limit_rad=min(self.tuning.bank_limit_rad, 1.4),
                             turn_efficiency=self.tuning.turn_efficiency)
        if throttle < control.CRUISE_THROTTLE:  # less power: the nose goes down to keep speed, and some speed goes
            speed *= 1.0 - 0.3 * (control.CRUISE_THROTTLE - throttle)
        new = step(self.state, command, params, self.tuning.wind, PHYSICS_DT_S,
                   alt_target_m=alt_target, airspeed_target_m_s=speed)
        if new.alt_m <= 0.0 and (self.field.landing is not None or not self.armed):  # the wheels touch
            for text in self.field.touch_down(self.runner):
                self._say(SEVERITY_INFO, text)
            return replace(new, alt_m=0.0, climb_rate_m_s=0.0, bank_rad=0.0, turn_rate_rad_s=0.0)
        return replace(new, alt_m=0.0, climb_rate_m_s=0.0) if new.alt_m < 0.0 else new  # held at the ground

    def _ground_step(self) -> AircraftState:
        """On the wheels: the take-off roll (AUTO, armed), else braking to a stop (then disarmed
        once the mission is over)."""
        rolling = self.field.takeoff is not None and self.armed and self.mode == Mode.AUTO
        self.throttle = 1.0 if rolling else 0.0
        _, self.nav = control.external(Command(bank_rad=0.0), self.state, self.state.heading_rad)
        new, event = self.field.roll(self.state, rolling=rolling, rotate_m_s=self.tuning.airspeed_min_m_s,
                                     dt_s=PHYSICS_DT_S)
        if event == "airborne":
            self._say(SEVERITY_INFO, "Takeoff: airborne")
        elif event == "stopped" and self.armed and self.runner.complete:
            self.armed = False
            self._say(SEVERITY_INFO, "Landed: disarmed")
        return new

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
        takeoff = self.field.bank_command(self.state, self.tuning.bank_limit_rad)
        if takeoff is not None:  # wings level on the runway heading
            command, self.nav = control.external(takeoff, self.state, self.state.heading_rad)
            return command
        try:
            guidance = self.runner.update(self.state, self.tuning, self.time_s)
        except (ValueError, ArithmeticError) as exc:  # an item the core cannot fly: never fatal
            self._leave_auto(f"Mission item {self.runner.current_seq} not flyable ({type(exc).__name__})")
            return self._lateral_command()
        altitude = self.runner.leg.altitude if self.runner.leg is not None else None
        if altitude is not None and altitude.reference == "terrain":
            self.set_terrain_alt_target(altitude.value_m)
        else:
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
        approach = self.field.approach_speed_m_s(self.tuning.airspeed_min_m_s, self.tuning.cruise_airspeed_m_s)
        if approach is not None:
            return approach
        commanded = self.speed_override_m_s
        if self.mode == Mode.GUIDED and self.guided_speed_m_s is not None:
            commanded = self.guided_speed_m_s
        elif self.mode == Mode.AUTO and self.runner.speed_m_s is not None:
            commanded = self.runner.speed_m_s
        if not commanded or math.isnan(commanded):
            return self.tuning.cruise_airspeed_m_s
        return min(max(commanded, self.tuning.airspeed_min_m_s), self.tuning.airspeed_max_m_s)

    def _say(self, severity: int, text: str) -> None:
        self.events.append(StatusText(severity=severity, text=text))

    def take_events(self) -> list[VehicleEvent]:
        """The queued events, oldest first; the queue is emptied."""
        events, self.events = self.events, []
        return events
